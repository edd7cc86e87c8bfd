// "Trippy heart" on the ground plane z = 0 (REFERENCE_IMPL.md §3.3; geometry "plane",
// fov "small"; after Shadertoy MltBWM). A heart shape repeating every 80 world units over
// an iterated fold of h (100 times); every iteration updates all
// three components from the OLD h (and the component order is permuted: h0 <- f(h0),
// h1 <- f(h2), h2 <- f(h1)).
in vec3 hitPosition;
in float hitMask;
in float hitDistance;

out float depth;  // RGBx: RGB + depth (4 channels; the plane normal is constant)

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 uv = hitPosition.xy;
  vec2 q = uv / 20.0 + 2.0;
  float p0 = (mod(q.x, 4.0) - 2.0) * 0.6;
  float p1 = (mod(q.y, 4.0) - 2.0) * 0.6;
  float py = -0.1 - 1.2 * p1 + abs(p0) * (1.0 - abs(p0));
  float r = sqrt(p0 * p0 + py * py);
  float d = 0.5;

  float mX = 0.2 * (sin(0.5 * iTime) + 1.0);
  float mY = 0.1 * (cos(0.5 * iTime) + 1.0);
  vec3 h = vec3(uv.x / 20.0 + 1.0, uv.y / 20.0 + 1.0, mX);
  // All iterations logged, as in the reference (a regular loop).
  #pragma shadetrace loop_class plain
  for (int i = 0; i < 100; i++) {
    float D = h.x * h.x + h.y * h.y + h.z * h.z;
    h = vec3(1.3 * abs(abs(h.x) / D - 1.0),
             0.7 * abs(abs(h.z) / D - mY),
             0.999 * abs(abs(h.y) / D - 1.0));
  }
  float D = h.x * h.x + h.y * h.y + h.z * h.z;
  vec3 b = vec3(0.5 * 1.3 * abs(abs(h.x) / D - 1.0),
                0.7 * abs(abs(h.z) / D - mY),
                0.999 * abs(abs(h.y) / D - 1.0));
  h.x *= 2.0;

  vec3 col = mix(b, h, smoothstep(-0.15, 0.15, d - r));
  fragColor = vec4(hitMask > 0.5 ? col : vec3(0.0), 1.0);
  depth = hitDistance;
}
