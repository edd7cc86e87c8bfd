// Conformance: integer and uint bit hashing. A Truchet tiling whose tile orientation and
// colours come from a PCG-style uint hash (wrapping multiplies, xor-shifts, rotations),
// with an xor bit pattern and float bit tricks (floatBitsToUint / uintBitsToFloat).
// Sine-based hash: no.

const float kTileSize = 48.0;

uint pcg_hash(uint v) {
  uint state = v * 747796405u + 2891336453u;
  uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
  return (word >> 22u) ^ word;
}

uint hash2(uvec2 v) { return pcg_hash(v.x ^ pcg_hash(v.y + 0x9e3779b9u)); }

uint rotate_left(uint x, uint k) { return (x << k) | (x >> (32u - k)); }

// A uint's top 23 bits as a float in [0, 1): the mantissa of a float in [1, 2), minus one.
float unit_float(uint h) { return uintBitsToFloat(0x3f800000u | (h >> 9u)) - 1.0; }

vec3 tile_color(uint h) {
  ivec3 bytes = ivec3(int(h & 255u), int((h >> 8u) & 255u), int((h >> 16u) & 255u));
  vec3 c = vec3(bytes) / 255.0;
  return 0.25 + 0.65 * c;
}

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 p = fragCoord / kTileSize;
  vec2 cell_f = floor(p);
  vec2 local = p - cell_f;
  uvec2 cell = uvec2(ivec2(cell_f) + ivec2(1000, 1000)) + uvec2(uint(iFrame), 0u);
  uint h = hash2(cell);

  // Flip the tile by the lowest bit; arcs are quarter circles around opposite corners.
  if ((h & 1u) == 1u) local.x = 1.0 - local.x;
  float d0 = abs(length(local) - 0.5);
  float d1 = abs(length(local - vec2(1.0)) - 0.5);
  float d = min(d0, d1);
  float line = 1.0 - smoothstep(0.06, 0.1, d);

  uint g = rotate_left(h, 7u) ^ (h >> 3u);
  vec3 background = tile_color(g) * (0.75 + 0.25 * unit_float(pcg_hash(g)));

  // A fine xor checker of pixel bits, modulated by the hash's population of set bits.
  uvec2 pixel = uvec2(fragCoord);
  uint pattern = ((pixel.x ^ pixel.y) >> 3u) & 1u;
  int set_bits = 0;
  for (int b = 0; b < 8; b++) set_bits += int((h >> uint(b)) & 1u);
  background *= 0.85 + 0.03 * float(pattern) * float(set_bits);

  // The sign bit of a float, tested as bits: darken the left half of each tile.
  float left = local.x - 0.5;
  if ((floatBitsToUint(left) & 0x80000000u) != 0u) background *= 0.9;

  vec3 color = mix(background, vec3(0.95, 0.93, 0.85), line);
  fragColor = vec4(color, 1.0);
}
