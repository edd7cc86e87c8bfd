// Image textures behind iChannel0-3: loaded with OpenImageIO, sampled bilinearly with
// repeat wrap, with a box-filtered mip pyramid so textureLod can pick (and blend) levels.
//
// Conventions (those of WebGL/Shadertoy): texel values are the file's values normalised to
// [0, 1] (no sRGB decoding); v = 0 is the BOTTOM row of the image file (Shadertoy flips
// images on upload); texel centres sit at (i + 0.5) / size. One- and two-channel images
// are grey (+ alpha), missing alpha is 1. Non-finite u or v samples as 0.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "runtime/texture_sampler.h"

namespace st {

// One mip level, RGBA interleaved, row 0 at the bottom (v = 0).
struct TextureLevel {
  int width = 0, height = 0;
  std::vector<float> rgba;
};

// A texture with its full mip chain (level 0 = the image, down to 1x1).
class Texture {
 public:
  Texture() = default;
  // `rgba` is level 0, row 0 at the bottom.
  Texture(int width, int height, std::vector<float> rgba);
  static Texture load(const std::string& path);  // throws std::runtime_error naming the file

  int width() const { return levels_.empty() ? 0 : levels_[0].width; }
  int height() const { return levels_.empty() ? 0 : levels_[0].height; }
  int level_count() const { return int(levels_.size()); }
  const TextureLevel& level(int i) const { return levels_[size_t(i)]; }
  // Bilinear within a level, linear between the two nearest levels (lod clamped to the chain).
  float sample(int component, float u, float v, float lod) const;
  // sample() of n lanes (lod may be null: 0), the same values: blocks of 16 lanes between
  // the same two levels with coordinates within int range (nearly every lookup) are
  // computed 16 at a time.
  void sample_lanes(int component, const float* u, const float* v, const float* lod, size_t n, float* out) const;
  // The texel (x, y) of `level`, exactly; 0 outside the level, the chain or the components.
  float fetch(int component, float x, float y, float level) const;

 private:
  float sample_level(const TextureLevel& l, int component, float u, float v) const;
  std::vector<TextureLevel> levels_;
};

class ImageTextureSampler : public TextureSampler {
 public:
  ImageTextureSampler() = default;
  // Loads every non-empty path; throws std::runtime_error "iChannelN: ..." on failure.
  explicit ImageTextureSampler(const std::array<std::string, 4>& paths);
  void set(int channel, Texture texture) { textures_[size_t(channel)] = std::move(texture); }
  const Texture& texture(int channel) const { return textures_[size_t(channel)]; }
  bool bound(int channel) const { return textures_[size_t(channel)].level_count() > 0; }

  // An unbound channel samples as 0.
  void sample(int channel, int component, const float* u, const float* v, const float* lod, size_t n,
              float* out) const override;
  void fetch(int channel, int component, const float* x, const float* y, const float* level, size_t n,
             float* out) const override;

 private:
  const Texture* bound_texture(int channel) const;  // nullptr: no such channel or nothing bound
  std::array<Texture, 4> textures_;
};

}  // namespace st
