// Deterministic generators for the shader suite's textures (the reference implementation's
// images are not published, so we make our own; shaders/README.md says what each is).
// Texels are stored as they are (no sRGB transfer: shaders read the stored value / 255,
// as Shadertoy does). Determinism is a property of the texels, not of the file bytes,
// which depend on the PNG library's compressor.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace st {

// 8-bit texels, interleaved, row 0 = the TOP row of the file. Textures are sampled with
// v = 0 at the bottom (runtime/texture.h), so generators think bottom-up and flip.
struct TextureImage {
  int width = 0, height = 0, channels = 0;  // channels: 1 (grey) or 3 (RGB)
  std::vector<uint8_t> texels;
  uint8_t& at(int x, int row_from_bottom, int c) {
    return texels[(size_t(height - 1 - row_from_bottom) * width + x) * channels + c];
  }
};

// Brick-wall normal map matching bricks.glsl's layout: 60 x 60 world units per tile
// (4 bricks of 15 x 5 per row, 12 rows, every other row shifted by 7.5, origin offset
// 0.28), stone bricks with tilted faces, chipped edges and a Brownian rock relief whose
// detail reaches the texel at any size, sunken grainy mortar on the brick's far sides.
// RGB = (n + 1) / 2 in world axes (x = u, y = v, z up).
TextureImage generate_brick_normal_map(int size);
// The unit normal generate_brick_normal_map(size) stores at texel (i, j), before 8-bit
// quantisation (computed alone, so a test can check texels of a map too large to remake).
std::array<double, 3> brick_normal_at(int size, int i, int j);
// Ken Perlin's permutation of 0..255 as a 256 x 1 grey image (texel i = perm[i]).
TextureImage generate_permutation_table();
const std::vector<int>& perlin_permutation();
// Per-texel uniform white noise, grey (Venice channel 0: the texture-based value noise).
TextureImage generate_grey_noise(int size, uint64_t seed);
// Tileable mottled stone/plaster colours (Venice channels 1-3, tri-planar material).
TextureImage generate_venice_material(int size, uint64_t seed);
// Blocks of warm window/lamp colours (Venice channels 4-6: building tint, lit rooms).
TextureImage generate_venice_light(int size, int block, uint64_t seed);
// Coloured floor tiles with grout (texture_maps.glsl, the "hit" branch).
TextureImage generate_tiles(int size, int tiles_per_side, uint64_t seed);
// Tileable white clouds on blue (texture_maps.glsl, the "miss" branch).
TextureImage generate_clouds(int size, uint64_t seed);

// Writes the texels as an 8-bit PNG through OpenImageIO, atomically; throws
// std::runtime_error naming the path on failure.
void write_png(const std::string& path, const TextureImage& image);

// Small textures are committed; large ones (tens of MB) are written by the build into
// shaders/textures/ (git-ignored), from these same recipes.
enum class TextureStorage { Committed, Built };

// The suite's textures: file name under shaders/textures/ and how to make it.
struct TextureRecipe {
  std::string file;
  std::string description;
  std::function<TextureImage()> generate;
  TextureStorage storage;
};
const std::vector<TextureRecipe>& suite_texture_recipes();

}  // namespace st
