#include "runtime/texture.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "runtime/image_io.h"
#include "runtime/input_file.h"

namespace st {

namespace {

constexpr uintmax_t kMaxTextureFileBytes = uintmax_t(1) << 30;
constexpr int kMaxTextureSide = 16384;

// Halves a level with a 2x2 box filter (odd sizes: the last row/column is reused).
TextureLevel downsample(const TextureLevel& src) {
  TextureLevel dst;
  dst.width = std::max(1, src.width / 2);
  dst.height = std::max(1, src.height / 2);
  dst.rgba.resize(size_t(dst.width) * dst.height * 4);
  for (int y = 0; y < dst.height; ++y)
    for (int x = 0; x < dst.width; ++x)
      for (int c = 0; c < 4; ++c) {
        float sum = 0;
        for (int dy = 0; dy < 2; ++dy)
          for (int dx = 0; dx < 2; ++dx) {
            const int sx = std::min(2 * x + dx, src.width - 1), sy = std::min(2 * y + dy, src.height - 1);
            sum += src.rgba[(size_t(sy) * src.width + sx) * 4 + c];
          }
        dst.rgba[(size_t(y) * dst.width + x) * 4 + c] = 0.25f * sum;
      }
  return dst;
}

// Wraps texel coordinate i (any integer-valued double) into [0, size).
inline int wrap(double i, int size) { return int(i - size * std::floor(i / size)); }

}  // namespace

Texture::Texture(int width, int height, std::vector<float> rgba) {
  if (width <= 0 || height <= 0 || rgba.size() != size_t(width) * height * 4)
    throw std::invalid_argument("Texture: rgba must hold width*height*4 values");
  levels_.push_back({width, height, std::move(rgba)});
  while (levels_.back().width > 1 || levels_.back().height > 1) levels_.push_back(downsample(levels_.back()));
}

Texture Texture::load(const std::string& path) {
  require_input_file(path, "texture", kMaxTextureFileBytes);
  const Image image = read_image(path, kMaxTextureSide);  // the float copy and its mips must fit
  const int w = image.width, h = image.height, nc = image.channels;
  if (nc > 4)
    throw std::runtime_error("texture '" + path + "' has " + std::to_string(nc) + " channels; at most 4 are bound");
  std::vector<float> rgba(size_t(w) * h * 4);
  const bool grey = nc <= 2;
  for (int y = 0; y < h; ++y) {
    const size_t src = size_t(h - 1 - y) * w;  // flip: row 0 = bottom
    for (int x = 0; x < w; ++x) {
      auto channel = [&](int c) { return image.plane(c)[src + size_t(x)]; };
      float* q = rgba.data() + (size_t(y) * w + x) * 4;
      q[0] = channel(0);
      q[1] = grey ? channel(0) : channel(1);
      q[2] = grey ? channel(0) : channel(2);
      q[3] = nc == 2 ? channel(1) : nc >= 4 ? channel(3) : 1.0f;
    }
  }
  return Texture(w, h, std::move(rgba));
}

float Texture::sample_level(const TextureLevel& l, int component, float u, float v) const {
  const double x = double(u) * l.width - 0.5, y = double(v) * l.height - 0.5;
  const double xf = std::floor(x), yf = std::floor(y);
  const float fx = float(x - xf), fy = float(y - yf);
  const int x0 = wrap(xf, l.width), x1 = wrap(xf + 1, l.width);
  const int y0 = wrap(yf, l.height), y1 = wrap(yf + 1, l.height);
  auto at = [&](int xi, int yi) { return l.rgba[(size_t(yi) * l.width + xi) * 4 + size_t(component)]; };
  const float top = at(x0, y0) + fx * (at(x1, y0) - at(x0, y0));
  const float bottom = at(x0, y1) + fx * (at(x1, y1) - at(x0, y1));
  return top + fy * (bottom - top);
}

float Texture::sample(int component, float u, float v, float lod) const {
  if (levels_.empty() || component < 0 || component > 3 || !std::isfinite(u) || !std::isfinite(v)) return 0.0f;
  const float max_level = float(levels_.size() - 1);
  const float l = std::isnan(lod) ? 0.0f : std::clamp(lod, 0.0f, max_level);
  const int l0 = int(l);
  const float f = l - float(l0);
  const float a = sample_level(levels_[size_t(l0)], component, u, v);
  if (f == 0.0f) return a;
  const float b = sample_level(levels_[size_t(l0) + 1], component, u, v);
  return a + f * (b - a);
}

namespace {

constexpr size_t kBlock = 16;

// sample_level's arithmetic for a block of lanes at |u|, |v| < 2^16 (texel coordinates fit
// an int), lane-parallel: the texel offsets of the four corners, then the blend, two loops
// the compiler vectorises.
inline void sample_level_block(const TextureLevel& l, int component, const float* u, const float* v, float* out) {
  const double width = l.width, height = l.height;
  const float* texels = l.rgba.data() + component;
  int i00[kBlock], i10[kBlock], i01[kBlock], i11[kBlock];
  float fx[kBlock], fy[kBlock];
  for (size_t k = 0; k < kBlock; ++k) {
    const double x = double(u[k]) * width - 0.5, y = double(v[k]) * height - 0.5;
    const double xf = std::floor(x), yf = std::floor(y);
    fx[k] = float(x - xf);
    fy[k] = float(y - yf);
    const int x0 = int(xf - width * std::floor(xf / width));  // wrap(), as sample_level
    const int y0 = int(yf - height * std::floor(yf / height));
    const int x1 = x0 + 1 == l.width ? 0 : x0 + 1, y1 = y0 + 1 == l.height ? 0 : y0 + 1;
    i00[k] = (y0 * l.width + x0) * 4;
    i10[k] = (y0 * l.width + x1) * 4;
    i01[k] = (y1 * l.width + x0) * 4;
    i11[k] = (y1 * l.width + x1) * 4;
  }
  for (size_t k = 0; k < kBlock; ++k) {
    const float a = texels[i00[k]], b = texels[i10[k]], c = texels[i01[k]], d = texels[i11[k]];
    const float top = a + fx[k] * (b - a), bottom = c + fx[k] * (d - c);
    out[k] = top + fy[k] * (bottom - top);
  }
}

}  // namespace

void Texture::sample_lanes(int component, const float* u, const float* v, const float* lod, size_t n,
                           float* out) const {
  if (levels_.empty() || component < 0 || component > 3) {
    std::fill(out, out + n, 0.0f);
    return;
  }
  const float max_level = float(levels_.size() - 1);
  for (size_t k0 = 0; k0 < n; k0 += kBlock) {
    const size_t m = std::min(kBlock, n - k0);
    // A block whose lanes lie between the same two levels (the integer part of sample()'s
    // clamped level is the same on every lane) at |u|, |v| < 2^16 takes sample()'s
    // arithmetic lane-parallel: both levels' bilinear samples, blended where the fraction
    // is not 0. The tests are branch-free loops that vectorise (a NaN lod fails lk > 0 and
    // gets level 0, as in sample()).
    float level[kBlock] = {};
    if (lod)
      for (size_t k = 0; k < m; ++k) {
        const float lk = lod[k0 + k];
        level[k] = lk > 0.0f ? std::min(lk, max_level) : 0.0f;
      }
    const int l0 = int(level[0]);
    unsigned same = m == kBlock;
    for (size_t k = 0; k < m; ++k)
      same &= unsigned(std::fabs(u[k0 + k]) < 65536.0f) & unsigned(std::fabs(v[k0 + k]) < 65536.0f) &
              unsigned(int(level[k]) == l0);
    if (!same) {
      for (size_t k = k0; k < k0 + m; ++k) out[k] = sample(component, u[k], v[k], lod ? lod[k] : 0.0f);
      continue;
    }
    float a[kBlock], b[kBlock], f[kBlock];
    bool blend = false;
    for (size_t k = 0; k < kBlock; ++k) {
      f[k] = level[k] - float(l0);
      blend |= f[k] != 0.0f;
    }
    sample_level_block(levels_[size_t(l0)], component, u + k0, v + k0, a);
    if (!blend) {
      std::copy_n(a, kBlock, out + k0);
      continue;
    }
    sample_level_block(levels_[size_t(l0) + 1], component, u + k0, v + k0, b);  // f != 0: l0 < max_level
    for (size_t k = 0; k < kBlock; ++k) out[k0 + k] = f[k] == 0.0f ? a[k] : a[k] + f[k] * (b[k] - a[k]);
  }
}

float Texture::fetch(int component, float x, float y, float level) const {
  // Compared as floats: NaN and values beyond int's range fail the tests too.
  if (component < 0 || component > 3 || !(level >= 0.0f && level < float(levels_.size()))) return 0.0f;
  const TextureLevel& l = levels_[size_t(level)];
  if (!(x >= 0.0f && x < float(l.width) && y >= 0.0f && y < float(l.height))) return 0.0f;
  return l.rgba[(size_t(y) * size_t(l.width) + size_t(x)) * 4 + size_t(component)];
}

ImageTextureSampler::ImageTextureSampler(const std::array<std::string, 4>& paths) {
  for (size_t i = 0; i < paths.size(); ++i) {
    if (paths[i].empty()) continue;
    try {
      textures_[i] = Texture::load(paths[i]);
    } catch (const std::exception& e) {
      throw std::runtime_error("iChannel" + std::to_string(i) + ": " + e.what());
    }
  }
}

const Texture* ImageTextureSampler::bound_texture(int channel) const {
  return channel >= 0 && channel <= 3 && bound(channel) ? &textures_[size_t(channel)] : nullptr;
}

void ImageTextureSampler::sample(int channel, int component, const float* u, const float* v, const float* lod,
                                 size_t n, float* out) const {
  const Texture* t = bound_texture(channel);
  if (t)
    t->sample_lanes(component, u, v, lod, n, out);
  else
    std::fill(out, out + n, 0.0f);
}

void ImageTextureSampler::fetch(int channel, int component, const float* x, const float* y, const float* level,
                                size_t n, float* out) const {
  const Texture* t = bound_texture(channel);
  for (size_t k = 0; k < n; ++k) out[k] = t ? t->fetch(component, x[k], y[k], level[k]) : 0.0f;
}

}  // namespace st
