// A small plane shader for the simplify tests: a sum of octaves whose later terms add
// little (a loop worth cutting), and a costly factor that hardly varies (worth a constant).
in vec3 hitPosition;
in float hitMask;

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 p = hitPosition.xy * 0.3;
  float v = 0.0;
  float amplitude = 0.5;
  for (int i = 0; i < 8; i++) {
    v += amplitude * (0.5 + 0.5 * sin(p.x * 3.0 + cos(p.y * 2.0 + float(i))));
    p = mat2(1.6, 1.2, -1.2, 1.6) * p;
    amplitude *= 0.35;
  }
  float glow = 1.0 + 0.001 * exp(sin(hitPosition.x) * cos(hitPosition.y));
  vec3 col = vec3(v, v * v, 1.0 - v) * glow;
  fragColor = vec4(hitMask > 0.5 ? col : vec3(0.0), 1.0);
}
