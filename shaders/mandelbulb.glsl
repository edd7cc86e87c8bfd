// Mandel-bulb, ray marched (REFERENCE_IMPL.md §3.4; geometry "none", fov
// "small_separable"; after Shadertoy, EvilRyu, with the reference's changes). Quirks kept:
// power 20 (not the usual 8), one-argument atan, rotY swapping y and z, the back light
// using -n.y (not multiplied by sun.y), and a miss test t > |ro| after the march.
in vec3 rayOrigin;
in vec3 rayDir;

// RGBx (7 channels): RGB, normal (3), t_ray (1).
out vec3 normal;
out float depth;

#pragma shadetrace blackbox rotY
#pragma shadetrace blackbox calcNormal

// Rotation about y whose output swaps y and z (the reference's helper, kept as is).
vec3 rotY(vec3 p, float a) {
  return vec3(cos(a) * p.x + sin(a) * p.z, -sin(a) * p.x + cos(a) * p.z, p.y);
}

// Distance estimate and orbit trap: (0.5 log(r) r / dr, min r).
vec2 mandelbulbDE(vec3 p) {
  vec3 q = rotY(p, 0.2 * iTime);
  vec3 z = q;
  float dr = 1.0;
  float t0 = 1.0;
  float r = 0.0;
  // Straight-line code in the reference (Python-unrolled): fully traced.
  #pragma shadetrace loop_class plain
  for (int i = 0; i < 4; i++) {
    r = length(z);
    if (r <= 2.0) {
      float theta = 20.0 * atan(z.y / z.x);
      float phi = 20.0 * (asin(z.z / r) + 0.1 * iTime);
      dr = pow(r, 19.0) * dr * 20.0 + 1.0;
      r = pow(r, 20.0);
      z = vec3(r * cos(theta) * cos(phi), r * sin(theta) * cos(phi), r * sin(phi)) + q;
      t0 = min(t0, r);
    }
  }
  return vec2(0.5 * log(r) * r / dr, t0);
}

// Central differences of the distance estimate, h = 0.001 (the reference's normal helper).
vec3 calcNormal(vec3 p) {
  const float h = 0.001;
  return normalize(vec3(mandelbulbDE(p + vec3(h, 0, 0)).x - mandelbulbDE(p - vec3(h, 0, 0)).x,
                        mandelbulbDE(p + vec3(0, h, 0)).x - mandelbulbDE(p - vec3(0, h, 0)).x,
                        mandelbulbDE(p + vec3(0, 0, h)).x - mandelbulbDE(p - vec3(0, 0, h)).x));
}

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec3 ro = rayOrigin;
  vec3 rd = rayDir;

  // Relaxed sphere tracing with over-step correction, 48 steps; keeps the t of least error.
  float t = length(ro) / 3.0;
  float resT = 0.0;
  float resC = 0.0;
  float maxErr = 1000.0;
  float d = 1.0;
  float pd = 100.0;
  float os = 0.0;
  float stepLen = 0.0;
  float err = 1000.0;
  #pragma shadetrace loop_class iterative
  for (int i = 0; i < 48; i++) {
    bool marching = err >= 0.0 && t <= 20.0;
    vec2 de = mandelbulbDE(ro + t * rd);
    d = marching ? de.x : d;
    bool grow = d > os;
    os = grow ? 0.4 * d * d / pd : 0.0;
    stepLen = grow ? d + os : -os;
    pd = grow ? d : 100.0;
    d = grow ? d : 1.0;
    err = marching ? d / t : err;
    bool better = marching && err < maxErr;
    maxErr = better ? err : maxErr;
    resT = better ? t : resT;
    resC = better ? de.y : resC;
    t = marching ? t + stepLen : t;
  }
  resT = t > length(ro) ? -1.0 : resT;

  bool hit = resT > 0.0;
  vec3 p = ro + resT * rd;
  vec3 n = calcNormal(p);
  vec3 sun = normalize(vec3(0.1, 0.8, 0.6));
  float dif = max(0.0, dot(n, sun));
  float sky = 0.6 + 0.4 * max(0.0, n.y);
  float bac = max(0.0, 0.3 + 0.7 * (-n.x * sun.x - n.y - n.z * sun.z));
  float A = 4.5 * dif + 0.8 * bac;
  float B = 0.6 * sky;
  vec3 lin = vec3(1.64, 1.27, 0.99) * A + vec3(0.6, 1.5, 1.0) * B;
  float tau = 3.0 + 4.2 * pow(resC, 0.55);
  vec3 col = lin * vec3(0.9, 0.8, 0.6) * 0.2 * (0.5 + 0.5 * sin(tau + vec3(0.0, 0.5, 1.0)));
  col = hit ? pow(col, vec3(0.45)) : vec3(0.0);
  col = 0.6 * col + 0.4 * col * col * (3.0 - 2.0 * col);
  col = 1.5 * col - 0.165 * (col.r + col.g + col.b);

  fragColor = vec4(col, 1.0);
  normal = n;
  depth = resT;
}
