// Gear wheel over a checkered floor, ray marched (REFERENCE_IMPL.md §3.5; geometry
// "none", fov "small"; adapted from iq's "primitives", wheel only). Quirks kept: the march
// continues while h >= 0.0004 t (no abs), lengthN has no absolute value, the wheel's teeth
// use atan2(p.x, p.y - 0.4), and the material of the last accepted step is kept.
in vec3 rayOrigin;
in vec3 rayDir;

// RGBx (9 channels): t (1), diffuse after shadow (1), specular (1), normal (3), RGB (3).
out float depth;
out float diffuse;
out float specular;
out vec3 normal;

#pragma shadetrace blackbox length2
#pragma shadetrace blackbox length8
#pragma shadetrace blackbox calcNormal

// lengthN(v) = (sum v_i^N)^(1/N); v^8 by squaring, so negative components are fine.
float length2(vec2 v) { return sqrt(v.x * v.x + v.y * v.y); }
float length2(vec3 v) { return sqrt(v.x * v.x + v.y * v.y + v.z * v.z); }
float length8(vec2 v) {
  vec2 v2 = v * v;
  vec2 v4 = v2 * v2;
  vec2 v8 = v4 * v4;
  return pow(v8.x + v8.y, 1.0 / 8.0);
}

// (distance, material): floor = 1, wheel = 78; the floor wins only when strictly closer.
vec2 map(vec3 p) {
  vec2 floorHit = vec2(p.y, 1.0);
  vec3 a = p - vec3(0.0, 0.4, 0.0);
  float torus = length8(vec2(length2(a.xy) - 0.2, a.z)) - 0.1;
  vec3 w = vec3(atan(p.x, p.y - 0.4) / (6.2831853 / 20.0), 0.02 + 0.5 * length2(a), p.z);
  w = mod(w, vec3(0.05, 0.05, 1.0)) - 0.5 * vec3(0.05, 0.05, 1.0);
  float e0 = abs(length2(w.xy)) - 0.02;
  float e1 = abs(w.z) - 0.6;
  float cylinder = min(max(e0, e1), 0.0) + length2(vec2(max(e0, 0.0), max(e1, 0.0)));
  vec2 wheel = vec2(max(-cylinder, torus), 78.0);
  return floorHit.x < wheel.x ? floorHit : wheel;
}

// Returns (t, material); material -1 for a miss.
vec2 castRay(vec3 ro, vec3 rd) {
  float tmin = 0.0;
  float tmax = 20.0;
  float tp = -ro.y / rd.y;
  if (tp > 0.0) tmax = min(tmax, tp);
  float t8 = (0.8 - ro.y) / rd.y;
  if (t8 > 0.0) {
    tmin = ro.y > 0.8 ? max(0.0, t8) : 0.0;
    tmax = ro.y > 0.8 ? tmax : min(tmax, t8);
  }
  float t = tmin;
  float m = -1.0;
  #pragma shadetrace loop_class iterative
  for (int i = 0; i < 128; i++) {
    vec2 res = map(ro + t * rd);
    bool go = res.x >= 0.0004 * t && t <= tmax;
    t += go ? res.x : 0.0;
    m = go ? res.y : m;
  }
  m = t > tmax ? -1.0 : m;
  return vec2(t, m);
}

float softShadow(vec3 ro, vec3 rd) {
  float res = 1.0;
  float t = 0.02;
  #pragma shadetrace loop_class iterative
  for (int i = 0; i < 16; i++) {
    bool go = res >= 0.005 && t <= 2.5;
    float h = map(ro + t * rd).x;
    res = go ? min(res, 8.0 * h / t) : res;
    t += go ? clamp(h, 0.02, 0.1) : 0.0;
  }
  return clamp(res, 0.0, 1.0);
}

float ambientOcclusion(vec3 pos, vec3 n) {
  float occ = 0.0;
  float sca = 1.0;
  #pragma shadetrace loop_class iterative
  for (int i = 0; i < 5; i++) {
    float hr = 0.01 + 0.03 * float(i);
    occ -= (map(pos + hr * n).x - hr) * sca;
    sca *= 0.95;
  }
  return clamp(1.0 - 3.0 * occ, 0.0, 1.0);
}

// Central differences of the scene distance, h = 0.5773 * 0.0005 (the normal helper).
vec3 calcNormal(vec3 p) {
  const float h = 0.5773 * 0.0005;
  return normalize(vec3(map(p + vec3(h, 0, 0)).x - map(p - vec3(h, 0, 0)).x,
                        map(p + vec3(0, h, 0)).x - map(p - vec3(0, h, 0)).x,
                        map(p + vec3(0, 0, h)).x - map(p - vec3(0, 0, h)).x));
}

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec3 ro = rayOrigin;
  vec3 rd = rayDir;
  vec3 sky = vec3(0.7, 0.9, 1.0) + 0.8 * rd.y;

  vec2 tm = castRay(ro, rd);
  float t = tm.x;
  float m = tm.y;
  bool hitAny = m > -0.5;
  vec3 pos = ro + t * rd;
  vec3 n = calcNormal(pos);
  vec3 ref = rd - 2.0 * dot(n, rd) * n;

  vec3 material = 0.45 + 0.35 * sin((m - 1.0) * vec3(0.05, 0.08, 0.10));
  float sa = sign(fract(0.5 * 5.0 * pos.x) - 0.5);
  float sb = sign(fract(0.5 * 5.0 * pos.z) - 0.5);
  float f = 0.5 - 0.5 * sa * sb;
  vec3 colour = m < 1.5 ? vec3(0.3 + 0.1 * f) : material;

  float occ = ambientOcclusion(pos, n);
  vec3 L = normalize(vec3(-0.4, 0.7, -0.6));
  vec3 hal = normalize(L - rd);
  float amb = clamp(0.5 + 0.5 * n.y, 0.0, 1.0);
  float dif = clamp(dot(n, L), 0.0, 1.0) * softShadow(pos, L);
  float bac = clamp(dot(n, normalize(vec3(-L.x, 0.0, -L.z))), 0.0, 1.0) * clamp(1.0 - pos.y, 0.0, 1.0);
  float dom = smoothstep(-0.2, 0.2, ref.y) * softShadow(pos, ref);
  float fre = pow(clamp(1.0 + dot(n, rd), 0.0, 1.0), 2.0);
  float spe = pow(clamp(dot(n, hal), 0.0, 1.0), 16.0) * dif *
              (0.04 + 0.96 * pow(clamp(1.0 + dot(hal, rd), 0.0, 1.0), 5.0));

  vec3 lin = 1.3 * dif * vec3(1.0, 0.8, 0.55) +
             occ * (0.4 * amb * vec3(0.4, 0.6, 1.0) + 0.4 * dom * vec3(0.4, 0.6, 1.0) +
                    0.5 * bac * vec3(0.25) + 0.25 * fre * vec3(1.0));
  vec3 col = colour * lin + 10.0 * spe * vec3(1.0, 0.9, 0.7);
  col = mix(col, vec3(0.8, 0.9, 1.0), 1.0 - exp(-0.0002 * t * t * t));
  col = clamp(hitAny ? col : sky, 0.0, 1.0);

  fragColor = vec4(pow(col, vec3(0.4545)), 1.0);
  depth = t;
  diffuse = dif;
  specular = spe;
  normal = n;
}
