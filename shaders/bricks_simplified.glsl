// SIMPLIFIED (the paper's genetic-programming variant): the simplex-noise value is the
// constant 0.5, so the noise call disappears; nothing else changes.
// Procedural brick wall on the ground plane z = 0 (REFERENCE_IMPL.md §3.2; geometry
// "plane", fov "regular"). iChannel0 = textures/brick_normal.png (our generated brick-wall
// normal map, tiling every 60 world units = 4 bricks x 12 rows) (iChannel1, the
// noise's permutation table, is not needed here).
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

float rand(float a, float b) { return fract(415.92653 * sin(12.9898 * a + 4.1414 * b)); }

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

  float noise = 0.5;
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
