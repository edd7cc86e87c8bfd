// SPDX-License-Identifier: MIT
// The AVX-512 forward kernel of the direct convolution (conv_kernel.h) and the leaky-ReLU
// backward pass. Compiled for AVX-512 whatever the build's target, and run only where the CPU
// has it (nn/simd.h); the generic kernels are in conv_kernel_generic.cpp.
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>

#include <algorithm>
#include <cstring>
#include <vector>

#include "nn/conv_kernel_paths.h"

// After the includes: only this file's own functions are compiled for AVX-512.
#pragma GCC push_options
#pragma GCC target("avx512f,avx512vl,avx512bw,avx512dq,fma")

namespace st::kernel {

namespace {

constexpr int kBlock = kPackedBlock;  // output channels per register tile

// One tile: 8 output channels x 3 vectors of 16 pixels, vector v enabled by mask m[v] (tails).
// The 24 accumulators are named variables: GCC keeps an array of __m512 in memory and stores it
// back on every iteration, which chains every FMA through a store and a reload.
#define ST_ACC_ROW(j) __m512 a##j##0 = _mm512_setzero_ps(), a##j##1 = a##j##0, a##j##2 = a##j##0;
#define ST_FMA_ROW(j)                                   \
  {                                                     \
    const __m512 wj = _mm512_set1_ps(w[j]);             \
    a##j##0 = _mm512_fmadd_ps(wj, b0, a##j##0);         \
    if (V > 1) a##j##1 = _mm512_fmadd_ps(wj, b1, a##j##1); \
    if (V > 2) a##j##2 = _mm512_fmadd_ps(wj, b2, a##j##2); \
  }
#define ST_STORE_ROW(j)                                              \
  if (j < rows) {                                                    \
    float* o = out + size_t(co0 + j) * c.out_plane;                  \
    const __m512 bias = _mm512_set1_ps(c.bias ? c.bias[co0 + j] : 0.0f); \
    store(o, a##j##0, bias, m0);                                     \
    if (V > 1) store(o + 16, a##j##1, bias, m1);                     \
    if (V > 2) store(o + 32, a##j##2, bias, m2);                     \
  }

// V = vectors of the tile that hold pixels (3, or fewer for a row's last, narrower tile).
template <bool Prefetch, bool Full, int V>
void tile(const DirectConv& c, const float* in, size_t in_plane, const float* packed_block, float* out, int co0,
          __mmask16 m0, __mmask16 m1, __mmask16 m2) {
  ST_ACC_ROW(0) ST_ACC_ROW(1) ST_ACC_ROW(2) ST_ACC_ROW(3) ST_ACC_ROW(4) ST_ACC_ROW(5) ST_ACC_ROW(6) ST_ACC_ROW(7)
  const int taps = c.tap_count;
  const int* tap = c.taps;
  const float* w = packed_block;
  for (int ci = 0; ci < c.in_channels; ++ci) {
    const float* base = in + size_t(ci) * in_plane;
    for (int t = 0; t < taps; ++t, w += kBlock) {
      const float* p = base + tap[t];
      // Full tiles load without masks: a masked load costs an extra uop on the FMA ports.
      const __m512 b0 = Full ? _mm512_loadu_ps(p) : _mm512_maskz_loadu_ps(m0, p);
      const __m512 b1 = V < 2 ? b0 : Full ? _mm512_loadu_ps(p + 16) : _mm512_maskz_loadu_ps(m1, p + 16);
      const __m512 b2 = V < 3 ? b0 : Full ? _mm512_loadu_ps(p + 32) : _mm512_maskz_loadu_ps(m2, p + 32);
      if (Prefetch) {  // the same tap two channels ahead; prefetches never fault
        const char* q = reinterpret_cast<const char*>(p + 2 * in_plane);
        _mm_prefetch(q, _MM_HINT_T0);
        _mm_prefetch(q + 64, _MM_HINT_T0);
        _mm_prefetch(q + 128, _MM_HINT_T0);
        _mm_prefetch(q + 188, _MM_HINT_T0);
      }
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

void direct_conv_rows_avx512(const DirectConv& c, int row0, int row1) {
  const int blocks = (c.out_channels + kBlock - 1) / kBlock;
  const size_t block_stride = size_t(c.in_channels) * c.tap_count * kBlock;
  const int step = std::max(1, c.row_step);
  // 1x1 with many input channels (layer 1's 200 trace channels): the tile's input (Cin x 48
  // pixels) is first gathered into a dense buffer. Otherwise its Cin lines, often a multiple of
  // 4 KB apart, share few L1 sets and are evicted before the next channel block reuses them
  // (the copy pays for 200 channels; for 48, whose lines survive, it would only cost).
  const bool gather = c.tap_count == 1 && c.in_channels > 64;
  // 3x3 on long rows (full-image inference): a band's input rows outgrow L2 and the loads wait
  // on L3; prefetching two channels ahead hides that wait, but only adds work on 128-pixel
  // training rows, whose input stays in L2 (bench_nn_speed times both shapes).
  const bool prefetch = c.tap_count > 1 && c.width >= 512;
  struct alignas(64) Line { float v[16]; };  // makes the buffer 64-byte aligned
  thread_local std::vector<Line> dense;      // 3 lines per channel
  if (gather && dense.size() < size_t(c.in_channels) * 3) dense.resize(size_t(c.in_channels) * 3);
  for (int phase = 0; phase < step; ++phase)
    for (int r = row0 + phase; r < row1; r += step) {
      const float* in_row = c.input + size_t(r) * c.in_row;
      float* out_row = c.output + size_t(r) * c.out_row;
      // Channel blocks inside the pixel tiles: the tile's input is read from L2 once and
      // reused from L1 by every block.
      for (int x = 0; x < c.width; x += 48) {
        const int n = std::min(48, c.width - x);
        const __mmask16 m0 = lanes(n), m1 = lanes(n - 16), m2 = lanes(n - 32);
        const float* in = in_row + x;
        size_t in_plane = c.in_plane;
        if (gather) {
          const bool prefetch_next = x + 48 < c.width;
          float* d = reinterpret_cast<float*>(dense.data());
          for (int ci = 0; ci < c.in_channels; ++ci, d += 48) {
            const float* s = in + size_t(ci) * c.in_plane;
            _mm512_store_ps(d, _mm512_maskz_loadu_ps(m0, s));
            _mm512_store_ps(d + 16, _mm512_maskz_loadu_ps(m1, s + 16));
            _mm512_store_ps(d + 32, _mm512_maskz_loadu_ps(m2, s + 32));
            if (prefetch_next) {  // the next tile's lines arrive during this tile's 6 blocks
              _mm_prefetch(reinterpret_cast<const char*>(s + 48), _MM_HINT_T1);
              _mm_prefetch(reinterpret_cast<const char*>(s + 64), _MM_HINT_T1);
              _mm_prefetch(reinterpret_cast<const char*>(s + 80), _MM_HINT_T1);
            }
          }
          in = reinterpret_cast<const float*>(dense.data());
          in_plane = 48;
        }
        for (int b = 0; b < blocks; ++b) {
          const float* pk = c.packed + b * block_stride;
          float* o = out_row + x;
          const int co0 = b * kBlock;
          if (n == 48) {
            if (prefetch)
              tile<true, true, 3>(c, in, in_plane, pk, o, co0, m0, m1, m2);
            else
              tile<false, true, 3>(c, in, in_plane, pk, o, co0, m0, m1, m2);
          } else if (n > 32) {
            tile<false, false, 3>(c, in, in_plane, pk, o, co0, m0, m1, m2);
          } else if (n > 16) {  // e.g. the last 32 pixels of a 128-pixel row: no idle third vector
            tile<false, false, 2>(c, in, in_plane, pk, o, co0, m0, m1, m2);
          } else {
            tile<false, false, 1>(c, in, in_plane, pk, o, co0, m0, m1, m2);
          }
        }
      }
    }
}

void leaky_backward_avx512(const float* g, const float* y, float slope, size_t n, float* out) {
  // Explicit vectors: GCC leaves the plain loop scalar (it reloads the slope through the
  // lambda capture each iteration), a fifth of a training step's memory passes.
  const __m512 s = _mm512_set1_ps(slope), zero = _mm512_setzero_ps();
  size_t i = 0;
  for (; i + 16 <= n; i += 16) {
    const __m512 gv = _mm512_loadu_ps(g + i);
    const __mmask16 pos = _mm512_cmp_ps_mask(_mm512_loadu_ps(y + i), zero, _CMP_GT_OQ);
    _mm512_storeu_ps(out + i, _mm512_mask_blend_ps(pos, _mm512_mul_ps(gv, s), gv));
  }
  for (; i < n; ++i) out[i] = y[i] > 0 ? g[i] : g[i] * slope;
}

}  // namespace st::kernel

#pragma GCC pop_options
#endif
