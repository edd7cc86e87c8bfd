#include "apps/lib/image/texture_gen.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "nn/parallel.h"
#include "runtime/image_io.h"

namespace st {

namespace {

// SplitMix64 finaliser: a well-mixed 64-bit hash, so texels depend only on (seed, key).
uint64_t mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

double hash01(uint64_t seed, int64_t a, int64_t b = 0, int64_t c = 0) {
  uint64_t h = mix64(seed ^ mix64(uint64_t(a) ^ mix64(uint64_t(b) ^ mix64(uint64_t(c)))));
  return double(h >> 11) * (1.0 / 9007199254740992.0);
}

int64_t wrap(int64_t i, int64_t n) { return ((i % n) + n) % n; }

double smooth(double t) { return t * t * (3 - 2 * t); }

// Value noise over a lattice of `period` cells per unit square, repeating exactly (so a
// texture made of it tiles), with lattice values lattice(i, j) in [0, 1). x, y in [0, 1).
template <class Lattice>
double periodic_value_noise(const Lattice& lattice, int64_t period, double x, double y) {
  const double fx = x * double(period), fy = y * double(period);
  const int64_t ix = int64_t(std::floor(fx)), iy = int64_t(std::floor(fy));
  const double tx = smooth(fx - double(ix)), ty = smooth(fy - double(iy));
  auto v = [&](int64_t i, int64_t j) { return lattice(wrap(i, period), wrap(j, period)); };
  const double a = v(ix, iy), b = v(ix + 1, iy), c = v(ix, iy + 1), d = v(ix + 1, iy + 1);
  return (a + (b - a) * tx) + ((c + (d - c) * tx) - (a + (b - a) * tx)) * ty;
}

double tileable_noise(uint64_t seed, int period, double x, double y) {
  return periodic_value_noise([seed](int64_t i, int64_t j) { return hash01(seed, i, j); }, period, x, y);
}

// Sum of octaves with doubling lattice periods, normalised to [0, 1].
double tileable_fbm(uint64_t seed, int base_period, int octaves, double x, double y) {
  double sum = 0, weight = 0, amplitude = 1;
  for (int o = 0; o < octaves; ++o) {
    sum += amplitude * tileable_noise(seed + uint64_t(o) * 7919, base_period << o, x, y);
    weight += amplitude;
    amplitude *= 0.5;
  }
  return sum / weight;
}

uint8_t to_byte(double v) { return uint8_t(std::lround(std::clamp(v, 0.0, 1.0) * 255.0)); }

TextureImage blank(int width, int height, int channels) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("texture size must be positive");
  TextureImage image;
  image.width = width;
  image.height = height;
  image.channels = channels;
  image.texels.assign(size_t(width) * height * channels, 0);
  return image;
}

// One SplitMix64 round over a lattice point: cheap enough for the 4096^2 rock map.
double lattice01(uint64_t seed, int64_t a, int64_t b) {
  return double(mix64(seed + uint64_t(a) * 0x9e3779b97f4a7c15ull + uint64_t(b) * 0xc2b2ae3d27d4eb4full) >> 11) *
         (1.0 / 9007199254740992.0);
}

// tileable_noise with the cheaper lattice hash.
double rock_noise(uint64_t seed, int64_t period, double x, double y) {
  return periodic_value_noise([seed](int64_t i, int64_t j) { return lattice01(seed, i, j); }, period, x, y);
}

// Brownian (1/f) rock relief: octaves from `base_period` lattice cells per tile down to one
// cell per texel, each with half the amplitude of the one before. Halving the amplitude as
// the frequency doubles gives every octave the same slope, so the normals carry detail at
// every scale down to the texel, as a photographed stone wall's do. Zero mean, in world units
// of height for amplitude 1 at the first octave.
double rock_relief(uint64_t seed, int base_period, int texels, double x, double y) {
  double sum = 0, amplitude = 1;
  for (int64_t period = base_period; period <= texels; period *= 2, amplitude *= 0.5)
    sum += amplitude * (rock_noise(seed + uint64_t(period), period, x, y) - 0.5);
  return sum;
}

// Height of the brick wall at texel (i, j) of a `size`^2 map of one 60 x 60 tile. The layout
// is bricks.glsl's (15 x 5 bricks, rows shifted by 7.5, origin 0.28, 0.5-wide mortar on the
// far sides); each brick's face is tilted a little, its edges chipped by noise, its surface
// rough at every scale; the mortar sits lower and is grainy.
double brick_wall_height(int size, int64_t i, int64_t j) {
  const double texel = 60.0 / size;
  const double u = (double(wrap(i, size)) + 0.5) * texel, v = (double(wrap(j, size)) + 0.5) * texel;
  const double x = u - 0.28, y = v - 0.28;
  auto fmod_pos = [](double a, double m) { return a - m * std::floor(a / m); };
  const double x_abs = fmod_pos(x, 15), y_abs = fmod_pos(y, 5);
  const bool even = fmod_pos(y, 10) < 5;
  const double x_sel = even ? x_abs : fmod_pos(x_abs + 7.5, 15);
  const int64_t brick_x = int64_t(std::floor((x - x_sel) / 15)), brick_y = int64_t(std::floor(y / 5));
  const double tu = u / 60.0, tv = v / 60.0;
  // Distance into the brick from its nearest edge, made ragged (chips up to ~0.4 units deep).
  const double edge = std::min({y_abs, 4.5 - y_abs, x_sel, 14.5 - x_sel});
  const double chipped = edge - 0.45 * rock_noise(31, 64, tu, tv) - 0.15 * rock_noise(37, 256, tu, tv);
  const double grain = rock_relief(41, 256, size, tu, tv);
  if (chipped <= 0) return 0.04 * grain;  // mortar
  const uint64_t id = uint64_t(brick_y) * 1000003ull + uint64_t(brick_x + 1000);
  const double tilt_x = 0.04 * (lattice01(53, int64_t(id), 0) - 0.5), tilt_y = 0.04 * (lattice01(53, int64_t(id), 1) - 0.5);
  const double face = 0.5 + tilt_x * (x_sel - 7.25) + tilt_y * (y_abs - 2.25);
  const double bevel = smooth(std::clamp(chipped / 0.35, 0.0, 1.0));
  return face * (0.4 + 0.6 * bevel) + 0.4 * rock_relief(43 + id, 8, size, tu, tv) + 0.03 * grain;
}

}  // namespace

const std::vector<int>& perlin_permutation() {
  static const std::vector<int> perm = {
      151, 160, 137, 91,  90,  15,  131, 13,  201, 95,  96,  53,  194, 233, 7,   225, 140, 36,  103, 30,
      69,  142, 8,   99,  37,  240, 21,  10,  23,  190, 6,   148, 247, 120, 234, 75,  0,   26,  197, 62,
      94,  252, 219, 203, 117, 35,  11,  32,  57,  177, 33,  88,  237, 149, 56,  87,  174, 20,  125, 136,
      171, 168, 68,  175, 74,  165, 71,  134, 139, 48,  27,  166, 77,  146, 158, 231, 83,  111, 229, 122,
      60,  211, 133, 230, 220, 105, 92,  41,  55,  46,  245, 40,  244, 102, 143, 54,  65,  25,  63,  161,
      1,   216, 80,  73,  209, 76,  132, 187, 208, 89,  18,  169, 200, 196, 135, 130, 116, 188, 159, 86,
      164, 100, 109, 198, 173, 186, 3,   64,  52,  217, 226, 250, 124, 123, 5,   202, 38,  147, 118, 126,
      255, 82,  85,  212, 207, 206, 59,  227, 47,  16,  58,  17,  182, 189, 28,  42,  223, 183, 170, 213,
      119, 248, 152, 2,   44,  154, 163, 70,  221, 153, 101, 155, 167, 43,  172, 9,   129, 22,  39,  253,
      19,  98,  108, 110, 79,  113, 224, 232, 178, 185, 112, 104, 218, 246, 97,  228, 251, 34,  242, 193,
      238, 210, 144, 12,  191, 179, 162, 241, 81,  51,  145, 235, 249, 14,  239, 107, 49,  192, 214, 31,
      181, 199, 106, 157, 184, 84,  204, 176, 115, 121, 50,  45,  127, 4,   150, 254, 138, 236, 205, 93,
      222, 114, 67,  29,  24,  72,  243, 141, 128, 195, 78,  66,  215, 61,  156, 180};
  return perm;
}

TextureImage generate_permutation_table() {
  TextureImage image = blank(256, 1, 1);
  for (int i = 0; i < 256; ++i) image.at(i, 0, 0) = uint8_t(perlin_permutation()[size_t(i)]);
  return image;
}

namespace {

// Normal from the heights of the four neighbours (central differences, world units).
std::array<double, 3> normal_from_heights(int size, double left, double right, double down, double up) {
  const double texel = 60.0 / size;
  const double dx = (right - left) / (2 * texel), dy = (up - down) / (2 * texel);
  const double len = std::sqrt(dx * dx + dy * dy + 1);
  return {-dx / len, -dy / len, 1 / len};
}

}  // namespace

std::array<double, 3> brick_normal_at(int size, int i, int j) {
  return normal_from_heights(size, brick_wall_height(size, i - 1, j), brick_wall_height(size, i + 1, j),
                             brick_wall_height(size, i, j - 1), brick_wall_height(size, i, j + 1));
}

TextureImage generate_brick_normal_map(int size) {
  TextureImage image = blank(size, size, 3);
  std::vector<double> h(size_t(size) * size);
  parallel_for(size_t(size), [&](size_t j) {
    for (int i = 0; i < size; ++i) h[j * size + size_t(i)] = brick_wall_height(size, i, int64_t(j));
  });
  auto H = [&](int i, int j) { return h[size_t(wrap(j, size)) * size + size_t(wrap(i, size))]; };
  parallel_for(size_t(size), [&](size_t row) {
    const int j = int(row);
    for (int i = 0; i < size; ++i) {
      const std::array<double, 3> n = normal_from_heights(size, H(i - 1, j), H(i + 1, j), H(i, j - 1), H(i, j + 1));
      for (int c = 0; c < 3; ++c) image.at(i, j, c) = to_byte(0.5 * (n[size_t(c)] + 1));
    }
  });
  return image;
}

TextureImage generate_grey_noise(int size, uint64_t seed) {
  TextureImage image = blank(size, size, 1);
  for (int j = 0; j < size; ++j)
    for (int i = 0; i < size; ++i) image.at(i, j, 0) = uint8_t(hash01(seed, i, j) * 256.0);
  return image;
}

TextureImage generate_venice_material(int size, uint64_t seed) {
  TextureImage image = blank(size, size, 3);
  int grain_octaves = 1;  // lattice periods 64, 128, ... down to two texels
  while ((64 << grain_octaves) <= size / 2) ++grain_octaves;
  for (int j = 0; j < size; ++j)
    for (int i = 0; i < size; ++i) {
      const double x = (i + 0.5) / size, y = (j + 0.5) / size;
      const double broad = tileable_fbm(seed, 4, 3, x, y);       // stains and patches
      const double grain = tileable_fbm(seed + 1, 64, grain_octaves, x, y);  // stone grain
      const double tint = tileable_noise(seed + 2, 8, x, y);     // warm vs grey plaster
      const double value = 0.35 + 0.45 * broad + 0.2 * (grain - 0.5);
      const double warm[3] = {0.95, 0.78, 0.6}, grey[3] = {0.8, 0.8, 0.78};
      for (int c = 0; c < 3; ++c) image.at(i, j, c) = to_byte(value * (warm[c] * tint + grey[c] * (1 - tint)));
    }
  return image;
}

TextureImage generate_venice_light(int size, int block, uint64_t seed) {
  TextureImage image = blank(size, size, 3);
  for (int j = 0; j < size; ++j)
    for (int i = 0; i < size; ++i) {
      const int bx = i / block, by = j / block;
      const double warmth = hash01(seed, bx, by, 0), brightness = hash01(seed, bx, by, 1);
      const double level = 0.25 + 0.75 * brightness;  // the shader multiplies by 4 and clamps
      const double rgb[3] = {1.0, 0.55 + 0.35 * warmth, 0.2 + 0.5 * warmth * warmth};
      const double flicker = 0.9 + 0.1 * hash01(seed + 1, i, j);
      for (int c = 0; c < 3; ++c) image.at(i, j, c) = to_byte(level * rgb[c] * flicker);
    }
  return image;
}

TextureImage generate_tiles(int size, int tiles_per_side, uint64_t seed) {
  TextureImage image = blank(size, size, 3);
  const double palette[4][3] = {{0.75, 0.3, 0.2}, {0.85, 0.8, 0.65}, {0.25, 0.35, 0.6}, {0.3, 0.55, 0.3}};
  for (int j = 0; j < size; ++j)
    for (int i = 0; i < size; ++i) {
      const double x = (i + 0.5) / size * tiles_per_side, y = (j + 0.5) / size * tiles_per_side;
      const int tx = int(x), ty = int(y);
      const double fx = x - tx, fy = y - ty;
      const bool grout = fx < 0.06 || fy < 0.06;
      const int pick = int(hash01(seed, tx, ty) * 4.0) & 3;
      const double speckle = 0.85 + 0.15 * tileable_fbm(seed + 3, 32, 2, (i + 0.5) / size, (j + 0.5) / size);
      for (int c = 0; c < 3; ++c) image.at(i, j, c) = to_byte(grout ? 0.15 : palette[pick][c] * speckle);
    }
  return image;
}

TextureImage generate_clouds(int size, uint64_t seed) {
  TextureImage image = blank(size, size, 3);
  for (int j = 0; j < size; ++j)
    for (int i = 0; i < size; ++i) {
      const double x = (i + 0.5) / size, y = (j + 0.5) / size;
      const double cover = std::clamp((tileable_fbm(seed, 4, 5, x, y) - 0.45) * 3.0, 0.0, 1.0);
      const double blue[3] = {0.3, 0.5, 0.9}, white[3] = {0.97, 0.97, 1.0};
      for (int c = 0; c < 3; ++c) image.at(i, j, c) = to_byte(blue[c] + (white[c] - blue[c]) * cover);
    }
  return image;
}

void write_png(const std::string& path, const TextureImage& image) {
  if (image.channels != 1 && image.channels != 3)
    throw std::invalid_argument("write_png: 1 or 3 channels expected");
  write_image_u8(path, image.texels.data(), image.width, image.height, image.channels);
}

const std::vector<TextureRecipe>& suite_texture_recipes() {
  // The two large ones (the reference's resolutions) are made by the build, not committed.
  static const std::vector<TextureRecipe> recipes = {
      {"brick_normal.png", "bricks: stone brick-wall normal map, 4096^2, 60 world units per tile, RGB = (n+1)/2",
       [] { return generate_brick_normal_map(4096); }, TextureStorage::Built},
      {"perm256.png", "bricks: Perlin's permutation table, 256x1 grey, texel i = perm[i]",
       [] { return generate_permutation_table(); }, TextureStorage::Committed},
      {"venice_noise.png", "venice channel 0: per-texel white grey noise, 1024^2",
       [] { return generate_grey_noise(1024, 101); }, TextureStorage::Built},
      {"venice_material.png", "venice channels 1-3: mottled stone/plaster colour, tileable, 1024^2",
       [] { return generate_venice_material(1024, 202); }, TextureStorage::Built},
      {"venice_light.png", "venice channels 4-6: blocks of warm window/lamp colours, 1024^2",
       [] { return generate_venice_light(1024, 32, 303); }, TextureStorage::Built},
      {"tiles.png", "texture_maps hit branch: coloured floor tiles with grout",
       [] { return generate_tiles(128, 4, 404); }, TextureStorage::Committed},
      {"clouds.png", "texture_maps miss branch: tileable white clouds on blue",
       [] { return generate_clouds(128, 505); }, TextureStorage::Committed},
  };
  return recipes;
}

}  // namespace st
