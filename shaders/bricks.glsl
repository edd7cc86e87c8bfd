// Procedural brick wall on the ground plane z = 0 (REFERENCE_IMPL.md §3.2; geometry
// "plane", fov "regular"). iChannel0 = textures/brick_normal.png (our generated brick-wall
// normal map, tiling every 60 world units = 4 bricks x 12 rows), iChannel1 =
// textures/perm256.png (Ken Perlin's permutation table, 256 x 1, for the simplex noise).
// Quirks kept: the mortar line is 0.5 wide and on one side of each brick only; the
// specular term is added to every channel.
in vec3 hitPosition;
in float hitMask;
in float hitDistance;
in vec3 rayDir;

// RGBx (11 channels): normal (3), specular (1), diffuse base*LN (3), RGB (3), depth (1).
out vec3 normal;
out float specular;
out vec3 albedo;
out float depth;

#pragma shadetrace blackbox rand
#pragma shadetrace blackbox permute
#pragma shadetrace blackbox simplexFractal

float rand(float a, float b) { return fract(415.92653 * sin(12.9898 * a + 4.1414 * b)); }

// perm[i mod 256], an exact texel fetch: at texel centres the bilinear weights are 0 and 1.
float permute(float i) {
  return floor(textureLod(iChannel1, vec2((i + 0.5) / 256.0, 0.5), 0.0).r * 255.0 + 0.5);
}

// g . d for Perlin's 12 edge gradients (1,1,0), (-1,1,0), ... indexed by h in [0, 12).
float gradDot(float h, vec3 d) {
  float a = h < 8.0 ? d.x : d.y;
  float b = h < 4.0 ? d.y : d.z;
  a = mod(h, 2.0) >= 1.0 ? -a : a;
  b = mod(floor(h / 2.0), 2.0) >= 1.0 ? -b : b;
  return a + b;
}

float corner(vec3 d, float h) {
  float t = max(0.0, 0.5 - dot(d, d));
  return t * t * t * t * gradDot(h, d);
}

// 3-D simplex noise (skew 1/3, unskew 1/6, corner radius^2 0.5, factor 23; §3.10).
float simplex3(vec3 p) {
  float s = (p.x + p.y + p.z) / 3.0;
  vec3 cell = floor(p + s);
  float t = (cell.x + cell.y + cell.z) / 6.0;
  vec3 x0 = p - (cell - t);
  vec3 i1;
  vec3 i2;
  if (x0.x >= x0.y) {
    if (x0.y >= x0.z) { i1 = vec3(1, 0, 0); i2 = vec3(1, 1, 0); }
    else if (x0.x >= x0.z) { i1 = vec3(1, 0, 0); i2 = vec3(1, 0, 1); }
    else { i1 = vec3(0, 0, 1); i2 = vec3(1, 0, 1); }
  } else {
    if (x0.y < x0.z) { i1 = vec3(0, 0, 1); i2 = vec3(0, 1, 1); }
    else if (x0.x < x0.z) { i1 = vec3(0, 1, 0); i2 = vec3(0, 1, 1); }
    else { i1 = vec3(0, 1, 0); i2 = vec3(1, 1, 0); }
  }
  vec3 x1 = x0 - i1 + 1.0 / 6.0;
  vec3 x2 = x0 - i2 + 2.0 / 6.0;
  vec3 x3 = x0 - 1.0 + 3.0 / 6.0;
  vec3 ii = mod(cell, 256.0);
  float g0 = mod(permute(ii.x + permute(ii.y + permute(ii.z))), 12.0);
  float g1 = mod(permute(ii.x + i1.x + permute(ii.y + i1.y + permute(ii.z + i1.z))), 12.0);
  float g2 = mod(permute(ii.x + i2.x + permute(ii.y + i2.y + permute(ii.z + i2.z))), 12.0);
  float g3 = mod(permute(ii.x + 1.0 + permute(ii.y + 1.0 + permute(ii.z + 1.0))), 12.0);
  return 23.0 * (corner(x0, g0) + corner(x1, g1) + corner(x2, g2) + corner(x3, g3));
}

// S(x, y) = 4 sum_k s3(2^k x / 10, 2^k y / 10, 10 k) / 2^k, k = 0..9 (one traced value).
float simplexFractal(float x, float y) {
  float sum = 0.0;
  float scale = 1.0;
  for (int k = 0; k < 10; k++) {
    sum += simplex3(vec3(scale * x / 10.0, scale * y / 10.0, 10.0 * float(k))) / scale;
    scale *= 2.0;
  }
  return 4.0 * sum;
}

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 uv = hitPosition.xy;
  vec3 n = normalize(2.0 * texture(iChannel0, uv / 60.0).rgb - 1.0);

  float x = uv.x - 0.28;
  float y = uv.y - 0.28;
  float xAbs = mod(x, 15.0);
  float yAbs = mod(y, 5.0);
  float row = 0.5 + 0.5 * sign(5.0 - mod(y, 10.0));
  bool even = row == 1.0;
  float stag = mod(xAbs + 7.5, 15.0);
  float xd = even ? x - xAbs : x - stag;
  float yd = y - yAbs;
  float darkness = 0.7 * rand(xd, yd) + 0.3;

  float noise = 0.5 + 0.5 * simplexFractal(x, y);
  vec3 light = vec3(0.98, 0.42, 0.24);
  vec3 dark = vec3(0.26, 0.06, 0.05);
  vec3 brick = (light * noise + dark * (1.0 - noise)) * darkness;
  vec3 mortar = vec3(0.7);
  bool inside = abs(yAbs - 5.0) >= 0.5 && abs((even ? xAbs : stag) - 15.0) >= 0.5;
  vec3 base = inside ? brick : mortar;

  vec3 L = normalize(vec3(0.3, 0.8, 1.0));
  vec3 V = -rayDir;
  float LN = max(dot(L, n), 0.0);
  vec3 R = 2.0 * LN * n - L;
  float spec = 0.2 * (LN > 0.0 ? pow(max(dot(R, V), 0.0), 0.2) : 0.0);
  vec3 diffuse = base * LN;
  vec3 col = diffuse + spec;

  bool hit = hitMask > 0.5;
  fragColor = vec4(hit ? col : vec3(0.0), 1.0);
  normal = n;
  specular = spec;
  albedo = diffuse;
  depth = hitDistance;
}
