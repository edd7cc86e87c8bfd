// SIMPLIFIED (loop perforation: scene march 140 -> 100 steps, simple march 50 -> 20).
// Venice: canal, bridges, houses with galleries and lit windows at night, ray marched
// (REFERENCE_IMPL.md §3.7; geometry "none", fov "small"; after Shadertoy MdXGW2 by
// reinder). Textures (our generated stand-ins for the reference's unpublished 7-channel
// 1024^2 stack): iChannel0 = textures/venice_noise.png (grey noise, channel 0),
// iChannel1 = textures/venice_material.png (material colour, channels 1-3), iChannel2 =
// textures/venice_light.png (window / light colours, channels 4-6). B(a, b) is a lookup
// at row a, column b in texels of a 1024^2 texture, repeating. Quirks kept: the street
// light test |bz| - zb <= 8.75, the reflected-building tint, the 11 - zc step bound.
in vec3 rayOrigin;
in vec3 rayDir;

// RGBx (7 channels): RGB, normal (3), total distance (1).
out vec3 normal;
out float depth;

#pragma shadetrace blackbox hash3
#pragma shadetrace blackbox textureNoise
#pragma shadetrace blackbox fbmT
#pragma shadetrace blackbox texcube
#pragma shadetrace blackbox calcNormal
#pragma shadetrace blackbox waterNormal

// ---- texture lookups (row a, column b, in texels of a 1024^2 tile) ----
float greyTexel(float a, float b) { return texture(iChannel0, vec2(b, a) / 1024.0).r; }
vec3 materialTexel(float a, float b) { return texture(iChannel1, vec2(b, a) / 1024.0).rgb; }
vec3 lightTexel(float a, float b) { return texture(iChannel2, vec2(b, a) / 1024.0).rgb; }

// Tri-planar material colour; P in units of the texture tile.
vec3 texcube(vec3 P, vec3 n) {
  return materialTexel(1024.0 * P.y, 1024.0 * P.z) * abs(n.x) +
         materialTexel(1024.0 * P.z, 1024.0 * P.x) * abs(n.y) +
         materialTexel(1024.0 * P.x, 1024.0 * P.y) * abs(n.z);
}

// Texture-based 3-D noise in [-0.5, 0.5]: x.z selects one of 64 shifted slices.
float textureNoise(vec3 x) {
  float slice = floor(64.0 * x.z);
  float a = 4096.0 * (x.x + 0.317 * slice);
  float b = 4096.0 * (x.y + 0.123 * slice);
  return mix(greyTexel(a, b), greyTexel(a + 4096.0 * 0.317, b + 4096.0 * 0.123), fract(64.0 * x.z)) - 0.5;
}

vec3 rotate3(vec3 p) {
  return vec3(-1.6 * p.y - 1.2 * p.z, 1.6 * p.x + 0.72 * p.y - 0.96 * p.z,
              1.2 * p.x - 0.96 * p.y + 1.28 * p.z);
}

float fbmT(vec3 p) { return 0.5 * textureNoise(p) + 0.25 * textureNoise(1.1 * rotate3(p)); }

vec3 hash3(float k) {
  return fract(sin(k + vec3(0.0, 1.0, 2.0)) * vec3(84.54531253, 42.145259123, 23.349041223));
}

// ---- distance primitives ----
float sdBox(vec3 p, vec3 b) {
  vec3 q = abs(p) - b;
  return min(max(q.x, max(q.y, q.z)), 0.0) + length(max(q, 0.0));
}
float udBox(vec3 p, vec3 b) { return length(max(abs(p) - b, 0.0)); }
float sdSphere(vec3 p, float s) { return length(p) - s; }
float cylXY(vec3 p, vec2 h) { return length(p.xy) - h.x; }
float cylXZ(vec3 p, vec2 h) { return max(length(p.xz) - h.x, abs(p.y) - h.y); }
float triPrism(vec3 p, vec2 h) {
  return max(abs(p.z) - h.y, max(0.866025 * abs(p.x) + 0.5 * p.y, -p.y) - 0.5 * h.x);
}
float subtract(float d1, float d2) { return max(-d2, d1); }
vec2 union2(vec2 a, vec2 b) { return a.x < b.x ? a : b; }  // (distance, material)

float canalX(float z) { return 20.0 * sin(0.02 * z); }

// (signed building index, building centre z)
vec2 buildingInfo(vec3 p) {
  float i = floor(p.z / 20.0 + 0.5);
  return vec2(i * sign(p.x + canalX(p.z)), 20.0 * i);
}

// (height, inset, hasGallery, flag2)
vec4 buildingParams(float idx) {
  vec3 h = hash3(idx);
  float hasGallery = ((0.5 - h.z >= 0.0 ? 1.0 : -1.0) + 1.0) / 2.0;
  float flag2 = ((0.25 - abs(h.z - 0.4) >= 0.0 ? 1.0 : -1.0) + 1.0) / 2.0;
  return vec4(20.0 + 4.5 * floor(7.0 * h.x), 12.0 * h.y, hasGallery, flag2);
}

float building(vec3 pos, float h) {
  vec3 t = pos.zyx;
  float rx = mod(t.x + 1.75, 3.5) - 1.75;
  float d = subtract(udBox(t, vec3(8.75, h, 8.75)),
                     subtract(min(sdBox(vec3(rx, mod(t.y + 4.5, 9.0) - 2.5, t.z - 5.0), vec3(1.0, 2.0, 4.0)),
                                  cylXY(vec3(rx, mod(t.y + 4.5, 9.0) - 4.5, t.z - 5.0), vec2(1.0, 4.0))),
                              udBox(vec3(t.x, t.y - h, t.z), vec3(9.0, 1.0, 9.0))));
  d = min(d, max(udBox(t, vec3(8.75, h, 8.75)),
                 min(udBox(vec3(rx, t.y, t.z - 8.45), vec3(0.05, h, 0.05)),
                     udBox(vec3(t.x, mod(t.y + 0.425, 1.75) - 0.875, t.z - 8.45), vec3(10.0, 0.05, 0.05)))));
  return d;
}

float gallery(vec3 pos) {
  vec3 t = pos.zyx;
  float rx = mod(t.x + 1.75, 3.5) - 1.75;
  return min(subtract(udBox(vec3(t.x, t.y, t.z - 2.5), vec3(8.75, 10.5, 0.125)),
                      min(sdBox(vec3(rx, t.y - 5.0, t.z - 5.0), vec3(1.6, 3.0, 10.0)),
                          cylXY(vec3(rx, t.y - 8.0, t.z - 5.0), vec2(1.6, 10.0)))),
             triPrism(vec3(t.z + 3.4, -44.4 + 3.9 * t.y, t.x), vec2(7.5, 8.7)));
}

float bridge(vec3 pos) {
  vec3 s = vec3(0.38 * pos.x, pos.y, pos.z);
  return subtract(min(sdBox(s, vec3(4.0, 2.0, 2.5)), triPrism(vec3(s.x, -8.0 + 3.0 * s.y, s.z), vec2(4.5, 2.5))),
                  cylXY(vec3(s.x, s.y + 1.5, s.z), vec2(3.8, 3.0)));
}

float mapSimple(vec3 p) {
  float x = -abs(p.x + canalX(p.z));
  vec2 r = vec2(udBox(vec3(x + 30.0, p.y - 1.0, p.z), vec3(20.0, 100.25, 99999.0)), 1.0);
  r = union2(r, vec2(bridge(vec3(x, p.y, mod(p.z + 60.0, 120.0) - 70.0)), 8.0));
  return min(r.x, p.y + 10.0);
}

// (distance, material): 1 quay, 8 bridge, 3 lamp glass, 4 lamp post, 2 house, 5 gallery.
vec2 map(vec3 p) {
  vec4 params = buildingParams(buildingInfo(p).x);
  float x = -abs(p.x + canalX(p.z));
  float zc = mod(p.z + 10.0, 20.0) - 10.0;
  vec2 r = vec2(udBox(vec3(x + 30.0, p.y, p.z), vec3(20.0, 0.25, 99999.0)), 1.0);
  r = union2(r, vec2(bridge(vec3(x, p.y, mod(p.z + 60.0, 120.0) - 70.0)), 8.0));
  r = union2(r, vec2(sdSphere(vec3(x + 11.5, p.y - 6.0, zc), 0.5), 3.0));
  r = union2(r, vec2(sdSphere(vec3(x + 11.5, p.y - 5.4, zc + 0.6), 0.35), 3.0));
  r = union2(r, vec2(sdSphere(vec3(x + 11.5, p.y - 5.4, zc - 0.6), 0.35), 3.0));
  r = union2(r, vec2(cylXZ(vec3(x + 11.5, p.y, zc), vec2(0.1, 6.0)), 4.0));
  vec2 b = vec2(x + 28.75 + params.y, p.y + 2.5);
  r = union2(r, vec2(building(vec3(b.x, b.y, zc), params.x + 2.5), 2.0));
  vec3 g = vec3(b.x - 11.25, b.y, zc);
  r = mix(r, union2(r, vec2(gallery(g), 5.0)), params.z);
  return vec2(min(r.x, 11.0 - zc), r.y);
}

float waterHeight(float x, float z) {
  vec2 m = vec2(0.02 * (0.8 * x - 0.6 * z) + 0.001 * iTime, 0.02 * (0.6 * x + 0.8 * z));
  float f = fbmT(vec3(1.9 * m.x, 1.9 * m.y, 0.01 * iTime));
  return 0.5 + 0.1 * f + 0.05 * sin(6.0 * m.x + 10.0 * f);
}

// Central differences (h = 0.1) of g = -bump * waterHeight / 0.2, constant 1 as y.
vec3 waterNormal(vec3 p, float bump) {
  const float h = 0.1;
  float s = -bump / 0.2;
  return normalize(vec3(s * (waterHeight(p.x + h, p.z) - waterHeight(p.x - h, p.z)), 1.0,
                        s * (waterHeight(p.x, p.z + h) - waterHeight(p.x, p.z - h))));
}

vec3 calcNormal(vec3 p) {
  const float h = 0.1;
  return normalize(vec3(map(p + vec3(h, 0, 0)).x - map(p - vec3(h, 0, 0)).x,
                        map(p + vec3(0, h, 0)).x - map(p - vec3(0, h, 0)).x,
                        map(p + vec3(0, 0, h)).x - map(p - vec3(0, 0, h)).x));
}

// Relaxed (0.9) sphere tracing of the full scene: (t, last h, material or -1).
vec3 march(vec3 ro, vec3 rd) {
  float t = 0.0;
  float h = 0.02;
  float m = 1.0;
  bool go = true;
  #pragma shadetrace loop_class iterative
  for (int i = 0; i < 100; i++) {
    go = go && abs(h) >= 0.01 && t <= 1500.0;
    t += go ? h : 0.0;
    vec2 res = map(ro + t * rd);
    m = res.y;
    h = 0.9 * res.x;
  }
  m = t > 1500.0 ? -1.0 : m;
  return vec3(t, h, m);
}

// Sphere tracing of the coarse scene (quays and bridges), to find where water is visible.
float marchSimple(vec3 ro, vec3 rd) {
  float t = 0.0;
  float h = 0.02;
  bool go = true;
  #pragma shadetrace loop_class iterative
  for (int i = 0; i < 20; i++) {
    go = go && abs(h) >= 0.01 && t <= 10000.0;
    t += go ? h : 0.0;
    h = mapSimple(ro + t * rd);
  }
  return t;
}

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec3 ro = rayOrigin;
  vec3 rd = rayDir;

  float dS = marchSimple(ro, rd);
  float dw = rd.y != 0.0 ? -ro.y / rd.y : -100.0;
  dw = min(dw, 1e5);
  dw = dw <= 0.0 ? -100.0 : dw;
  bool refl = dw > 0.0 && dw < dS;
  ro = ro + (refl ? dw : 0.0) * rd;
  float depthAtWater = map(ro).x;
  float total = refl ? dw : 0.0;
  float bump = 0.2 * (1.0 - smoothstep(0.0, 200.0, dw));
  vec3 wn = refl ? waterNormal(ro, bump) : vec3(0.0);
  rd = rd - (refl ? 2.0 * dot(wn, rd) : 0.0) * wn;
  vec3 hit = march(ro, rd);
  float t = hit.x;
  float m = hit.z;
  total += t;

  vec3 l = normalize(vec3(-2.5, 1.7, 2.5));
  vec3 col = 0.3 * (1.1 * vec3(0.15, 0.15, 0.4) - 0.4 * rd.y) +
             vec3(2.0, 1.5, 0.8) * 0.015 * pow(clamp(dot(rd, l), 0.0, 1.0), 32.0);
  vec3 pos = ro + t * rd;
  bool hitB = m > -0.5 && total < 500.0;
  vec2 info = buildingInfo(pos);
  float idx = info.x;
  float zb = info.y;
  vec4 params = buildingParams(idx);
  float height = params.x;
  float inset = params.y;
  float hasGallery = params.z;
  vec3 lp = vec3(11.5 * sign(idx) - canalX(zb), 6.0, zb);
  vec3 lig = normalize(lp - pos);

  vec3 nor = calcNormal(pos);
  vec3 mat = texcube(0.3 * pos, nor) * (abs(m - 5.0) < 0.5 ? 0.2 : 0.4);
  vec3 orig = mat;
  mat = abs(m - 3.0) < 0.5 ? 160.0 * vec3(1.3, 1.1, 0.4) : mat;
  mat = abs(m - 2.0) < 0.5 ? mat * clamp(4.0 * lightTexel(1457.27 * idx, 1457.27 * idx), 0.0, 1.0) : mat;
  float amb = clamp(0.5 + 0.5 * nor.y, 0.0, 1.0);
  float dif = max(dot(nor, lig), 0.0);
  bool galleryTop = abs(m - 5.0) < 0.5 && pos.y > 7.9;
  dif = galleryTop ? abs(dot(nor, lig)) : dif;
  mat = galleryTop ? vec3(0.3, 0.0, 0.0) : mat;
  vec3 toLamp = lp - pos;
  dif /= dot(toLamp, toLamp);
  float bac = max(0.2 + 0.8 * dot(nor, normalize(vec3(-lig.x, 0.0, -lig.z))), 0.0);
  vec3 lcol = abs(hasGallery - 1.0) < 0.5 && pos.y > 10.5 ? vec3(2.9, 1.65, 0.65) : vec3(1.3, 0.6, 0.4);
  col = hitB ? mat * (60.0 * dif * lcol + 0.1 * amb * vec3(0.1, 0.15, 0.3) + 0.1 * bac * vec3(0.09, 0.03, 0.01)) : col;

  // Interior lights: a room behind each window is lit or dark, decided by the noise.
  float s = sign(idx);
  bool inRoom = (pos.x + canalX(pos.z)) * s > inset + 20.25 && abs(pos.z - zb) < 8.5 &&
                pos.y < height - 0.5 && hitB;
  float rx = 3.5 * floor((pos.z - zb + 5.0) / 3.5) + 10.0 * floor((zb + 5.0) / 10.0);
  float ry = 9.0 * floor(pos.y / 9.0);
  bool on = inRoom && textureNoise(vec3(1.15321 * s * rx, 1.15321 * s * ry, 0.0005 * iTime)) > -0.1;
  vec3 rl = vec3((inset + 23.25) * s - canalX(rx - 5.0), ry + 5.5, rx - 5.0);
  vec3 ld = rl - pos;
  col += on ? orig * 120.0 * max(dot(nor, ld) / length(ld), 0.0) / dot(ld, ld) * lightTexel(126.05 * rx, 126.05 * ry)
            : vec3(0.0);

  // Street lights of the three nearest lamp positions along z.
  float bz = 2.0 * floor(pos.z / 2.0) - 2.0;
  #pragma shadetrace loop_class iterative
  for (int i = 0; i < 3; i++) {
    vec2 info2 = buildingInfo(vec3(pos.x, pos.y, bz));
    bool go = abs(bz) - info2.y <= 8.75 && hitB;
    float inset2 = go ? buildingParams(info2.x).y : inset;
    vec3 rl2 = vec3((inset2 + 19.25) * s - canalX(bz), 7.7 - 1.5 * abs(sin(0.3 * bz)), bz);
    vec3 ld2 = rl2 - pos;
    float w = bz * iTime * 0.0001 * 0.1231 * 1024.0;
    col += go ? mat * 6.0 * max(dot(nor, ld2) / length(ld2), 0.0) / dot(ld2, ld2) * lightTexel(w, w) : vec3(0.0);
    bz += 2.0;
  }

  col *= refl && hitB ? 0.9 * vec3(0.8, 0.9, 1.0) * (0.5 + clamp(2.0 * depthAtWater, 0.0, 0.5)) : vec3(1.0);
  fragColor = vec4(pow(clamp(col, 0.0, 1.0), vec3(0.45)) * vec3(1.03, 1.02, 1.0), 1.0);
  normal = nor;
  depth = total;
}
