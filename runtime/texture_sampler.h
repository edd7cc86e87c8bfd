// The black box behind Op::Texture: the executor asks it for one component of
// iChannel<channel> at many (u, v, lod) lanes at once. runtime/texture.* implements it
// with OpenImageIO-loaded images (bilinear, repeat wrap, mip levels for textureLod).
#pragma once

#include <cstddef>

namespace st {

class TextureSampler {
 public:
  virtual ~TextureSampler() = default;
  // out[k] = component `component` of iChannel<channel> at (u[k], v[k]) with level of
  // detail lod[k], for k in [0, n). Must be thread-safe (called from worker threads).
  virtual void sample(int channel, int component, const float* u, const float* v, const float* lod,
                      size_t n, float* out) const = 0;
  // texelFetch: out[k] = that component of the texel (x[k], y[k]) of level[k] (whole numbers),
  // 0 outside the level or the mip chain.
  virtual void fetch(int channel, int component, const float* x, const float* y, const float* level, size_t n,
                     float* out) const = 0;
};

}  // namespace st
