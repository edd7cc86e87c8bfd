// SPDX-License-Identifier: MIT
#include "nn/concat.h"

#include <cstring>
#include <stdexcept>

namespace st {

Tensor concat_channels(const std::vector<const Tensor*>& parts) {
  if (parts.empty()) throw std::invalid_argument("concat_channels: no inputs");
  const Tensor& first = *parts[0];
  int channels = 0;
  for (const Tensor* p : parts) {
    if (p->n() != first.n() || p->h() != first.h() || p->w() != first.w())
      throw std::invalid_argument("concat_channels: shape " + p->shape_string() + " does not match " +
                                  first.shape_string() + " outside the channel dimension");
    channels += p->c();
  }
  Tensor y(first.n(), channels, first.h(), first.w());
  const size_t plane = first.plane_size();
  for (int n = 0; n < first.n(); ++n) {
    int c0 = 0;
    for (const Tensor* p : parts) {
      if (p->c()) std::memcpy(y.plane(n, c0), p->plane(n, 0), sizeof(float) * plane * p->c());
      c0 += p->c();
    }
  }
  return y;
}

std::vector<Tensor> split_channels(const Tensor& x, const std::vector<int>& channels) {
  int total = 0;
  for (int c : channels) total += c;
  if (total != x.c())
    throw std::invalid_argument("split_channels: parts sum to " + std::to_string(total) + " channels, tensor " +
                                x.shape_string());
  std::vector<Tensor> parts;
  const size_t plane = x.plane_size();
  int c0 = 0;
  for (int c : channels) {
    Tensor part(x.n(), c, x.h(), x.w());
    for (int n = 0; n < x.n(); ++n)
      if (c) std::memcpy(part.plane(n, 0), x.plane(n, c0), sizeof(float) * plane * c);
    c0 += c;
    parts.push_back(std::move(part));
  }
  return parts;
}

Tensor center_crop(const Tensor& x, int h, int w) {
  if (h > x.h() || w > x.w() || h < 0 || w < 0)
    throw std::invalid_argument("center_crop: cannot crop " + x.shape_string() + " to " + std::to_string(h) + "x" +
                                std::to_string(w));
  Tensor y(x.n(), x.c(), h, w);
  const int oy = (x.h() - h) / 2, ox = (x.w() - w) / 2;
  for (int n = 0; n < x.n(); ++n)
    for (int c = 0; c < x.c(); ++c)
      for (int r = 0; r < h; ++r)
        std::memcpy(y.plane(n, c) + size_t(r) * w, x.plane(n, c) + size_t(r + oy) * x.w() + ox, sizeof(float) * w);
  return y;
}

}  // namespace st
