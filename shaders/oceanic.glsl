// Ocean under a cloudy sky, height-field ray marched (REFERENCE_IMPL.md §3.6; geometry
// "none", fov "small"; after Shadertoy 4sXGRM by Frankenburgh). No gamma. Noises and the
// water normal are helpers (black boxes); the wave sum, the height-field trace, the clouds
// and the cloud-shadow "fog" loops are flagged iterative as the reference flagged them.
in vec3 rayOrigin;
in vec3 rayDir;

// RGBx (7 channels): dist (1), RGB (3), water normal (3).
out float depth;
out vec3 normal;

#pragma shadetrace blackbox rand
#pragma shadetrace blackbox hash
#pragma shadetrace blackbox noise2
#pragma shadetrace blackbox fbm2
#pragma shadetrace blackbox noise3
#pragma shadetrace blackbox fbm3
#pragma shadetrace blackbox waterNormal

const vec3 kLight = vec3(0.10644926, 0.26612315, 0.95804333);
const vec3 kFogColour = vec3(0.5, 0.7, 1.1);
const vec3 kSkyBottom = vec3(0.6, 0.8, 1.2);
const vec3 kSkyTop = vec3(0.05, 0.2, 0.5);
const vec3 kReflectedSky = vec3(0.025, 0.10, 0.20);
const vec3 kWaterColour = vec3(0.2, 0.25, 0.3);
const float kWaterLevel = 70.0;

float rand(vec2 c) { return fract(415.92653 * sin(12.9898 * c.x + 4.1414 * c.y)); }
float hash(float k) { return fract(415.92653 * cos(k)); }

// 2-D value noise, smoothstep-weighted bilinear interpolation of the lattice hashes.
float noise2(vec2 p) {
  vec2 i = floor(p);
  vec2 f = fract(p);
  vec2 u = f * f * (3.0 - 2.0 * f);
  float a = rand(i);
  float b = rand(i + vec2(1.0, 0.0));
  float c = rand(i + vec2(0.0, 1.0));
  float d = rand(i + vec2(1.0, 1.0));
  return mix(mix(a, b, u.x), mix(c, d, u.x), u.y);
}

vec2 rotate2(vec2 p) { return vec2(1.6 * p.x + 1.2 * p.y, -1.2 * p.x + 1.6 * p.y); }

float fbm2(vec2 p) {
  vec2 p1 = rotate2(p);
  vec2 p2 = rotate2(p1);
  vec2 p3 = rotate2(p2);
  return 0.5 * noise2(p) + 0.25 * noise2(p1) + 0.1666 * noise2(p2) + 0.0834 * noise2(p3);
}

// 3-D value noise on the lattice index k = x + 57 y + 113 z.
float noise3(vec3 x) {
  vec3 i = floor(x);
  vec3 f = fract(x);
  vec3 u = f * f * (3.0 - 2.0 * f);
  float k = i.x + 57.0 * i.y + 113.0 * i.z;
  float x00 = mix(hash(k + 0.0), hash(k + 1.0), u.x);
  float x10 = mix(hash(k + 57.0), hash(k + 58.0), u.x);
  float x01 = mix(hash(k + 113.0), hash(k + 114.0), u.x);
  float x11 = mix(hash(k + 170.0), hash(k + 171.0), u.x);
  return mix(mix(x00, x10, u.y), mix(x01, x11, u.y), u.z);
}

vec3 rotate3(vec3 p) {
  return vec3(-1.6 * p.y - 1.2 * p.z, 1.6 * p.x + 0.72 * p.y - 0.96 * p.z,
              1.2 * p.x - 0.96 * p.y + 1.28 * p.z);
}

float fbm3(vec3 p) {
  vec3 p1 = 1.1 * rotate3(p);
  vec3 p2 = 1.2 * rotate3(p1);
  vec3 p3 = rotate3(p2);
  return 0.5 * noise3(p) + 0.25 * noise3(p1) + 0.1666 * noise3(p2) + 0.0834 * noise3(p3);
}

float water(float x, float z) {
  vec2 s1 = iTime * vec2(0.096, 0.072);
  vec2 s2 = iTime * vec2(0.38, -0.26);
  float w = 4.5 * sin(0.021 * x + s2.x) + 4.0 * sin(0.0172 * x + 0.010 * z + 1.121 * s2.x) -
            4.0 * sin(0.00104 * x + 0.005 * z + 0.121 * s2.x) +
            5.0 * sin(0.02221 * x + 0.01233 * z + 3.437 * s2.x) +
            2.5 * sin(0.03112 * x + 0.01122 * z + 4.269 * s2.x);
  w -= 24.0 * fbm2(0.004 * vec2(x, z) - 0.5 * s2);
  float amp = 6.0;
  #pragma shadetrace loop_class iterative
  for (int i = 0; i < 7; i++) {
    w -= amp * abs(sin(3.14159265 * (noise2(0.01 * vec2(x, z) + s1) - 0.5)));
    amp *= 0.51;
    s1 *= 1.841;
    vec2 xz = 0.9331 * vec2(1.6 * x - 1.2 * z, 1.2 * x + 1.6 * z);
    x = xz.x;
    z = xz.y;
  }
  return w + kWaterLevel;
}

// Central differences with h = -0.4 and a constant 1 as the y component.
vec3 waterNormal(vec3 p) {
  const float h = -0.4;
  return normalize(vec3(water(p.x + h, p.z) - water(p.x - h, p.z), 1.0,
                        water(p.x, p.z + h) - water(p.x, p.z - h)));
}

float traceWater(vec3 ro, vec3 rd) {
  float t = -ro.y / rd.y;
  float st = 0.5;
  bool flip = false;
  float oldH = 0.0;
  #pragma shadetrace loop_class iterative
  for (int i = 0; i < 20; i++) {
    st = t > 500.0 ? 1.0 : st;
    st = t > 800.0 ? 2.0 : st;
    st = t > 1500.0 ? 3.0 : st;
    vec3 p = ro + t * rd;
    float h = p.y - water(p.x, p.z);
    t += max(1.0, abs(h)) * st * sign(h);
    flip = h * oldH < 0.0 ? true : flip;
    st = flip ? st / 2.0 : st;
    oldH = h;
  }
  return t;
}

vec3 skyColour(vec3 ro, vec3 rd) {
  float sd = clamp(dot(rd, kLight), 0.0, 1.0);
  float tSky = pow(1.0 - max(0.7 * rd.y, 0.0), 15.0);
  vec3 sky = 0.8 * (kSkyBottom * tSky + kSkyTop * (1.0 - tSky)) +
             0.47 * vec3(1.6, 1.4, 1.0) * pow(sd, 350.0) + 0.4 * vec3(0.8, 0.9, 1.0) * pow(sd, 2.0);

  vec3 sum = vec3(0.0);
  float a = 0.0;
  #pragma shadetrace loop_class iterative
  for (int q = 0; q < 3; q++) {
    float fq = float(q);
    bool go = a <= 0.98;
    float c = (12.0 * fq + 350.0 - ro.y) / rd.y;
    vec3 cp = ro + c * rd + vec3(831.0, 321.0 + 0.15 * fq - 16.0 * iTime, 1330.0 + 180.0 * iTime);
    float alpha = 0.9 * smoothstep(0.5, 1.0, fbm3(0.0015 * cp));
    vec3 localColour = mix(vec3(1.1, 1.05, 1.0), 0.7 * vec3(0.4, 0.4, 0.3), alpha);
    alpha = (1.0 - a) * alpha;
    sum = go ? sum + localColour * alpha : sum;
    a = go ? a + alpha : a;
  }
  float beta = smoothstep(0.7, 1.0, a);
  sum /= a + 0.0001;
  sum -= 0.6 * vec3(0.8, 0.75, 0.7) * pow(sd, 13.0) * beta;
  sum += 0.2 * vec3(1.3, 1.2, 1.0) * pow(sd, 5.0) * (1.0 - beta);
  return mix(sky, sum, a * (1.0 - tSky));
}

// Cloud shadow on the water: how much of the reflected ray escapes the cloud layer.
float cloudShadow(vec3 start, vec3 rd) {
  float s = 0.0;
  float q2 = 0.0;
  float q3 = 0.0;
  #pragma shadetrace loop_class iterative
  for (int i = 0; i < 10; i++) {
    float c = (q2 + 350.0 - start.y) / rd.y;
    vec3 cp = start + c * rd + vec3(831.0, 321.0 + q3 - 16.0 * iTime, 1330.0 + 180.0 * iTime);
    float alpha = smoothstep(0.5, 1.0, fbm3(0.0015 * cp));
    s += (1.0 - s) * alpha;
    bool go = s <= 0.98;
    q2 += go ? 120.0 : 0.0;
    q3 += go ? 0.15 : 0.0;
  }
  return clamp(1.0 - s, 0.0, 1.0);
}

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec3 ro = rayOrigin;
  vec3 rd = rayDir;

  float dist = traceWater(ro, rd);
  vec3 sky = skyColour(ro, rd);

  vec3 wpos = ro + dist * rd;
  vec3 n = waterNormal(wpos);
  vec3 rr = reflect(rd, n);
  float refl = 1.0 - clamp(rr.y, 0.0, 1.0);
  float fog = cloudShadow(wpos + 20.0 * rr, rr);
  float sh = 0.7 * smoothstep(0.2, 1.0, fog) + 0.3;
  float wsky = refl * sh;
  float wwat = (1.0 - refl) * sh;
  float sd = clamp(dot(rr, kLight), 0.0, 1.0);
  vec3 c = wsky * kReflectedSky + wwat * kWaterColour + vec3(0.003, 0.005, 0.005) * (wpos.y - 40.0);
  c += wsky * (0.5 * pow(sd, 10.0) + 0.25 * pow(sd, 3.5) + 0.75 * pow(sd, 300.0)) * vec3(1.5, 1.3, 1.0);
  float fo = 1.0 - exp(-pow(0.0003 * dist, 1.5));
  vec3 fco = kFogColour + 0.6 * vec3(0.6, 0.5, 0.4) * pow(sd, 4.0);
  c = mix(c, fco, fo);

  vec3 col = rd.y < 0.0 && dist < 20000.0 ? c : sky;
  fragColor = vec4(col, 1.0);
  depth = dist;
  normal = n;
}
