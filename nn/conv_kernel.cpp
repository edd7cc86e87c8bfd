// SPDX-License-Identifier: MIT
#include "nn/conv_kernel.h"

#include <algorithm>
#include <cstring>

#include "nn/conv_kernel_paths.h"
#include "nn/parallel.h"
#include "nn/simd.h"

namespace st::kernel {

std::vector<float> pack_weights(const float* weights, int out_channels, int in_channels, int taps) {
  const int blocks = (out_channels + kPackedBlock - 1) / kPackedBlock;
  std::vector<float> packed(size_t(blocks) * in_channels * taps * kPackedBlock, 0.0f);
  for (int co = 0; co < out_channels; ++co)
    for (int ci = 0; ci < in_channels; ++ci)
      for (int t = 0; t < taps; ++t)
        packed[((size_t(co / kPackedBlock) * in_channels + ci) * taps + t) * kPackedBlock + co % kPackedBlock] =
            weights[(size_t(co) * in_channels + ci) * taps + t];
  return packed;
}

void direct_conv_rows(const DirectConv& c, int row0, int row1) {
#if defined(__x86_64__) || defined(__i386__)
  if (active_isa() == Isa::Avx512) return direct_conv_rows_avx512(c, row0, row1);
#endif
  direct_conv_rows_generic(c, row0, row1);
}

void weight_grad_rows(const WeightGrad& a, int row0, int row1, float* dw) {
#if defined(__x86_64__) || defined(__i386__)
  if (active_isa() == Isa::Avx512) return weight_grad_rows_avx512(a, row0, row1, dw);
#endif
  weight_grad_rows_generic(a, row0, row1, dw);
}

void leaky_backward(const float* g, const float* y, float slope, size_t n, float* out) {
#if defined(__x86_64__) || defined(__i386__)
  if (active_isa() == Isa::Avx512) return leaky_backward_avx512(g, y, slope, n, out);
#endif
  leaky_backward_generic(g, y, slope, n, out);
}

void leaky_backward_padded(const float* g, const float* y, float slope, int h, int w, float* dst, int ph, int pw,
                           int top, int left) {
  for (int r = 0; r < ph; ++r) {
    float* row = dst + size_t(r) * pw;
    const int sy = r - top;
    if (sy < 0 || sy >= h) {
      std::memset(row, 0, sizeof(float) * pw);
      continue;
    }
    const int x0 = std::clamp(left, 0, pw), x1 = std::clamp(left + w, x0, pw);
    std::fill(row, row + x0, 0.0f);
    const size_t s = size_t(sy) * w + (x0 - left);
    leaky_backward(g + s, y + s, slope, size_t(x1 - x0), row + x0);
    std::fill(row + x1, row + pw, 0.0f);
  }
}

double sum_floats(const float* v, size_t n) {
  double lane[8] = {};
  size_t i = 0;
  for (; i + 8 <= n; i += 8)
    for (int j = 0; j < 8; ++j) lane[j] += v[i + j];
  for (; i < n; ++i) lane[i % 8] += v[i];
  double s = 0;
  for (double l : lane) s += l;
  return s;
}

void add_partials(const float* partials, size_t tasks, size_t size, float* grad) {
  constexpr size_t kBlock = 2048;
  parallel_for((size + kBlock - 1) / kBlock, [&](size_t b) {
    const size_t i0 = b * kBlock, i1 = std::min(size, i0 + kBlock);
    double total[kBlock] = {};
    for (size_t task = 0; task < tasks; ++task) {
      const float* part = partials + task * size;
      for (size_t i = i0; i < i1; ++i) total[i - i0] += part[i];
    }
    for (size_t i = i0; i < i1; ++i) grad[i] += float(total[i - i0]);
  });
}

void pad_planes(const float* src, int channels, int h, int w, float* dst, int ph, int pw, int top, int left) {
  for (int c = 0; c < channels; ++c) {
    float* d = dst + size_t(c) * ph * pw;
    const float* s = src + size_t(c) * h * w;
    for (int y = 0; y < ph; ++y) {
      float* row = d + size_t(y) * pw;
      const int sy = y - top;
      if (sy < 0 || sy >= h) {
        std::memset(row, 0, sizeof(float) * pw);
        continue;
      }
      const int x0 = std::clamp(left, 0, pw), x1 = std::clamp(left + w, x0, pw);
      std::fill(row, row + x0, 0.0f);
      const int sx0 = x0 - left;
      std::memcpy(row + x0, s + size_t(sy) * w + sx0, sizeof(float) * (x1 - x0));
      std::fill(row + x1, row + pw, 0.0f);
    }
  }
}

}  // namespace st::kernel
