// SPDX-License-Identifier: MIT
#include "nn/conv_kernel.h"

#include <immintrin.h>

#include <algorithm>
#include <cstring>

namespace st::kernel {

namespace {

constexpr int kBlock = 8;  // output channels per register tile

// One tile: 8 output channels x 3 vectors of 16 pixels, vector v enabled by mask m[v] (tails).
// The 24 accumulators are named variables: GCC keeps an array of __m512 in memory and stores it
// back on every iteration, which costs two thirds of the speed.
#define ST_ACC_ROW(j) __m512 a##j##0 = _mm512_setzero_ps(), a##j##1 = a##j##0, a##j##2 = a##j##0;
#define ST_FMA_ROW(j)                                   \
  {                                                     \
    const __m512 wj = _mm512_set1_ps(w[j]);             \
    a##j##0 = _mm512_fmadd_ps(wj, b0, a##j##0);         \
    a##j##1 = _mm512_fmadd_ps(wj, b1, a##j##1);         \
    a##j##2 = _mm512_fmadd_ps(wj, b2, a##j##2);         \
  }
#define ST_STORE_ROW(j)                                              \
  if (j < rows) {                                                    \
    float* o = out + size_t(co0 + j) * c.out_plane;                  \
    const __m512 bias = _mm512_set1_ps(c.bias ? c.bias[co0 + j] : 0.0f); \
    store(o, a##j##0, bias, m0);                                     \
    store(o + 16, a##j##1, bias, m1);                                \
    store(o + 32, a##j##2, bias, m2);                                \
  }

void tile(const DirectConv& c, const float* in, const float* packed_block, float* out, int co0, __mmask16 m0,
          __mmask16 m1, __mmask16 m2) {
  ST_ACC_ROW(0) ST_ACC_ROW(1) ST_ACC_ROW(2) ST_ACC_ROW(3) ST_ACC_ROW(4) ST_ACC_ROW(5) ST_ACC_ROW(6) ST_ACC_ROW(7)
  const int taps = c.tap_count;
  const int* tap = c.taps;
  const size_t in_plane = c.in_plane;
  const float* w = packed_block;
  for (int ci = 0; ci < c.in_channels; ++ci) {
    const float* base = in + size_t(ci) * in_plane;
    for (int t = 0; t < taps; ++t, w += kBlock) {
      const float* p = base + tap[t];
      const __m512 b0 = _mm512_maskz_loadu_ps(m0, p);
      const __m512 b1 = _mm512_maskz_loadu_ps(m1, p + 16);
      const __m512 b2 = _mm512_maskz_loadu_ps(m2, p + 32);
      ST_FMA_ROW(0) ST_FMA_ROW(1) ST_FMA_ROW(2) ST_FMA_ROW(3) ST_FMA_ROW(4) ST_FMA_ROW(5) ST_FMA_ROW(6) ST_FMA_ROW(7)
    }
  }
  const int rows = std::min(kBlock, c.out_channels - co0);
  const __m512 slope = _mm512_set1_ps(c.slope);
  const bool leaky = c.leaky;
  auto store = [&](float* o, __m512 acc, __m512 bias, __mmask16 m) {
    __m512 y = _mm512_add_ps(acc, bias);
    if (leaky)  // y > 0 ? y : slope*y, exactly as the scalar path and backward's mask
      y = _mm512_mask_blend_ps(_mm512_cmp_ps_mask(y, _mm512_setzero_ps(), _CMP_GT_OQ), _mm512_mul_ps(y, slope), y);
    _mm512_mask_storeu_ps(o, m, y);
  };
  ST_STORE_ROW(0) ST_STORE_ROW(1) ST_STORE_ROW(2) ST_STORE_ROW(3)
  ST_STORE_ROW(4) ST_STORE_ROW(5) ST_STORE_ROW(6) ST_STORE_ROW(7)
}

#undef ST_ACC_ROW
#undef ST_FMA_ROW
#undef ST_STORE_ROW

__mmask16 lanes(int n) { return n <= 0 ? 0 : n >= 16 ? 0xFFFF : __mmask16((1u << n) - 1u); }

}  // namespace

std::vector<float> pack_weights(const float* weights, int out_channels, int in_channels, int taps) {
  const int blocks = (out_channels + kBlock - 1) / kBlock;
  std::vector<float> packed(size_t(blocks) * in_channels * taps * kBlock, 0.0f);
  for (int co = 0; co < out_channels; ++co)
    for (int ci = 0; ci < in_channels; ++ci)
      for (int t = 0; t < taps; ++t)
        packed[((size_t(co / kBlock) * in_channels + ci) * taps + t) * kBlock + co % kBlock] =
            weights[(size_t(co) * in_channels + ci) * taps + t];
  return packed;
}

void direct_conv_rows(const DirectConv& c, int row0, int row1) {
  const int blocks = (c.out_channels + kBlock - 1) / kBlock;
  const size_t block_stride = size_t(c.in_channels) * c.tap_count * kBlock;
  for (int r = row0; r < row1; ++r) {
    const float* in_row = c.input + size_t(r) * c.in_row;
    float* out_row = c.output + size_t(r) * c.out_row;
    for (int x = 0; x < c.width; x += 48) {
      const int n = std::min(48, c.width - x);
      const __mmask16 m0 = lanes(n), m1 = lanes(n - 16), m2 = lanes(n - 32);
      for (int b = 0; b < blocks; ++b)
        tile(c, in_row + x, c.packed + b * block_stride, out_row + x, b * kBlock, m0, m1, m2);
    }
  }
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
