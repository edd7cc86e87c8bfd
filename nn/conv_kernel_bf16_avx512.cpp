// SPDX-License-Identifier: MIT
// The AVX-512 BF16 kernel of conv_kernel_bf16.h. Compiled for AVX-512 BF16 whatever the build's
// target, and run only where the CPU has it (kernel::bf16_available()).
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>

#include <algorithm>
#include <vector>

#include "nn/conv_kernel_paths.h"

// After the includes: only this file's own functions are compiled for AVX-512 BF16.
#pragma GCC push_options
#pragma GCC target("avx512f,avx512vl,avx512bw,avx512dq,avx512bf16,fma")

namespace st::kernel {

namespace {

constexpr int kBlock = 8;  // output channels per register tile (pack_weights_bf16's block)

// Two fp32 vectors -> one vector of 16 words, lane x = (bf16(hi[x]) << 16) | bf16(lo[x]).
inline __m512i pair_words(__m512 lo, __m512 hi) {
  // cvtne2ps gives lo's 16 halves, then hi's; the permutation interleaves them.
  const __m512i interleave = _mm512_set_epi16(31, 15, 30, 14, 29, 13, 28, 12, 27, 11, 26, 10, 25, 9, 24, 8, 23, 7,
                                              22, 6, 21, 5, 20, 4, 19, 3, 18, 2, 17, 1, 16, 0);
  return _mm512_permutexvar_epi16(interleave, (__m512i)_mm512_cvtne2ps_pbh(hi, lo));
}

inline __m512 finish(__m512 acc, float bias, bool leaky, __m512 slope) {
  __m512 y = _mm512_add_ps(acc, _mm512_set1_ps(bias));
  if (leaky)  // y > 0 ? y : slope*y, as the fp32 kernels
    y = _mm512_mask_blend_ps(_mm512_cmp_ps_mask(y, _mm512_setzero_ps(), _CMP_GT_OQ), _mm512_mul_ps(y, slope), y);
  return y;
}

// Named accumulators, as in conv_kernel_avx512.cpp: GCC keeps an array of vectors in memory.
#define ST_ACC_ROW(j) __m512 a##j##0 = _mm512_setzero_ps(), a##j##1 = a##j##0, a##j##2 = a##j##0;
#define ST_DOT_ROW(j)                                                       \
  {                                                                         \
    const __m512bh wj = (__m512bh)_mm512_set1_epi32(int(w[j]));             \
    a##j##0 = _mm512_dpbf16_ps(a##j##0, wj, b0);                            \
    if (V > 1) a##j##1 = _mm512_dpbf16_ps(a##j##1, wj, b1);                 \
    if (V > 2) a##j##2 = _mm512_dpbf16_ps(a##j##2, wj, b2);                 \
  }
// Output rows j and j + 1 (channels co0 + j, co0 + j + 1): one pair plane, or two fp32 planes.
#define ST_STORE_PAIR(j, k)                                                                          \
  if (j < rows) {                                                                                    \
    const float bj = c.bias ? c.bias[co0 + j] : 0.0f;                                                \
    const float bk = c.bias && k < rows ? c.bias[co0 + k] : 0.0f;                                    \
    if (c.out_pairs) {                                                                               \
      uint32_t* o = out_pairs + size_t((co0 + j) / 2) * c.out_plane;                                 \
      _mm512_mask_storeu_epi32(o, m0, pair_words(finish(a##j##0, bj, leaky, slope), finish(a##k##0, bk, leaky, slope))); \
      if (V > 1)                                                                                     \
        _mm512_mask_storeu_epi32(o + 16, m1,                                                         \
                                 pair_words(finish(a##j##1, bj, leaky, slope), finish(a##k##1, bk, leaky, slope))); \
      if (V > 2)                                                                                     \
        _mm512_mask_storeu_epi32(o + 32, m2,                                                         \
                                 pair_words(finish(a##j##2, bj, leaky, slope), finish(a##k##2, bk, leaky, slope))); \
    } else {                                                                                         \
      float* o = out_floats + size_t(co0 + j) * c.out_plane;                                         \
      _mm512_mask_storeu_ps(o, m0, finish(a##j##0, bj, leaky, slope));                               \
      if (V > 1) _mm512_mask_storeu_ps(o + 16, m1, finish(a##j##1, bj, leaky, slope));               \
      if (V > 2) _mm512_mask_storeu_ps(o + 32, m2, finish(a##j##2, bj, leaky, slope));               \
      if (k < rows) {                                                                                \
        o += c.out_plane;                                                                            \
        _mm512_mask_storeu_ps(o, m0, finish(a##k##0, bk, leaky, slope));                             \
        if (V > 1) _mm512_mask_storeu_ps(o + 16, m1, finish(a##k##1, bk, leaky, slope));             \
        if (V > 2) _mm512_mask_storeu_ps(o + 32, m2, finish(a##k##2, bk, leaky, slope));             \
      }                                                                                              \
    }                                                                                                \
  }

// One tile: 8 output channels x V vectors of 16 pixels (V < 3: a row's last, narrower tile).
// `in` is pair plane 0 at the tile's first pixel.
template <bool Prefetch, bool Full, int V>
void tile(const DirectConvBf16& c, const uint32_t* in, size_t in_plane, const uint32_t* packed_block,
          uint32_t* out_pairs, float* out_floats, int co0, __mmask16 m0, __mmask16 m1, __mmask16 m2) {
  ST_ACC_ROW(0) ST_ACC_ROW(1) ST_ACC_ROW(2) ST_ACC_ROW(3) ST_ACC_ROW(4) ST_ACC_ROW(5) ST_ACC_ROW(6) ST_ACC_ROW(7)
  const int pairs = channel_pairs(c.in_channels);
  const int taps = c.tap_count;
  const int* tap = c.taps;
  const uint32_t* w = packed_block;
  for (int p = 0; p < pairs; ++p) {
    const uint32_t* base = in + size_t(p) * in_plane;
    for (int t = 0; t < taps; ++t, w += kBlock) {
      const uint32_t* q = base + tap[t];
      const __m512bh b0 = (__m512bh)(Full ? _mm512_loadu_si512(q) : _mm512_maskz_loadu_epi32(m0, q));
      const __m512bh b1 = V < 2 ? b0 : (__m512bh)(Full ? _mm512_loadu_si512(q + 16) : _mm512_maskz_loadu_epi32(m1, q + 16));
      const __m512bh b2 = V < 3 ? b0 : (__m512bh)(Full ? _mm512_loadu_si512(q + 32) : _mm512_maskz_loadu_epi32(m2, q + 32));
      if (Prefetch) {  // the same tap one pair plane ahead; prefetches never fault
        const char* f = reinterpret_cast<const char*>(q + in_plane);
        _mm_prefetch(f, _MM_HINT_T0);
        _mm_prefetch(f + 64, _MM_HINT_T0);
        _mm_prefetch(f + 128, _MM_HINT_T0);
        _mm_prefetch(f + 188, _MM_HINT_T0);
      }
      ST_DOT_ROW(0) ST_DOT_ROW(1) ST_DOT_ROW(2) ST_DOT_ROW(3) ST_DOT_ROW(4) ST_DOT_ROW(5) ST_DOT_ROW(6) ST_DOT_ROW(7)
    }
  }
  const int rows = std::min(kBlock, c.out_channels - co0);
  const __m512 slope = _mm512_set1_ps(c.slope);
  const bool leaky = c.leaky;
  ST_STORE_PAIR(0, 1) ST_STORE_PAIR(2, 3) ST_STORE_PAIR(4, 5) ST_STORE_PAIR(6, 7)
}

#undef ST_ACC_ROW
#undef ST_DOT_ROW
#undef ST_STORE_PAIR

__mmask16 lanes(int n) { return n <= 0 ? 0 : n >= 16 ? 0xFFFF : __mmask16((1u << n) - 1u); }

// The tile's fp32 input planes (48 pixels from `s`) as dense pair lines, 48 words per pair.
// The next tile's lines are prefetched: the first layer reads its input planes (one per trace
// channel) from memory, too many streams for the hardware prefetcher to follow.
void gather_floats(const DirectConvBf16& c, const float* s, __mmask16 m0, __mmask16 m1, __mmask16 m2, uint32_t* d) {
  const __mmask16 m[3] = {m0, m1, m2};
  for (int ci = 0; ci < c.in_channels; ci += 2, d += 48, s += 2 * c.in_plane) {
    const bool second = ci + 1 < c.in_channels;
    for (int k = 0; k < (second ? 2 : 1); ++k)
      for (int v = 0; v < 3; ++v) _mm_prefetch(reinterpret_cast<const char*>(s + k * c.in_plane + 48 + 16 * v), _MM_HINT_T1);
    for (int v = 0; v < 3; ++v) {
      const __m512 lo = _mm512_maskz_loadu_ps(m[v], s + 16 * v);
      const __m512 hi = second ? _mm512_maskz_loadu_ps(m[v], s + c.in_plane + 16 * v) : _mm512_setzero_ps();
      _mm512_store_si512(d + 16 * v, pair_words(lo, hi));
    }
  }
}

}  // namespace

void direct_conv_rows_bf16_avx512(const DirectConvBf16& c, int row0, int row1) {
  const int blocks = (c.out_channels + kBlock - 1) / kBlock;
  const size_t block_stride = size_t(channel_pairs(c.in_channels)) * c.tap_count * kBlock;
  const int step = std::max(1, c.row_step);
  const bool gather = c.floats != nullptr;  // 1x1 on fp32 planes (checked by the caller)
  // As the fp32 kernel: 3x3 on long rows prefetches the next pair plane's lines.
  const bool prefetch = c.tap_count > 1 && c.width >= 512;
  struct alignas(64) Line { uint32_t v[16]; };
  thread_local std::vector<Line> dense;  // 3 lines per pair
  const size_t dense_lines = size_t(channel_pairs(c.in_channels)) * 3;
  if (gather && dense.size() < dense_lines) dense.resize(dense_lines);
  for (int phase = 0; phase < step; ++phase)
    for (int r = row0 + phase; r < row1; r += step) {
      uint32_t* out_pairs = c.out_pairs ? c.out_pairs + size_t(r) * c.out_row : nullptr;
      float* out_floats = c.out_floats ? c.out_floats + size_t(r) * c.out_row : nullptr;
      for (int x = 0; x < c.width; x += 48) {
        const int n = std::min(48, c.width - x);
        const __mmask16 m0 = lanes(n), m1 = lanes(n - 16), m2 = lanes(n - 32);
        const uint32_t* in;
        size_t in_plane;
        if (gather) {
          gather_floats(c, c.floats + size_t(r) * c.in_row + x, m0, m1, m2, dense.data()->v);
          in = dense.data()->v;
          in_plane = 48;
        } else {
          in = c.pairs + size_t(r) * c.in_row + x;
          in_plane = c.in_plane;
        }
        uint32_t* op = out_pairs ? out_pairs + x : nullptr;
        float* of = out_floats ? out_floats + x : nullptr;
        for (int b = 0; b < blocks; ++b) {
          const uint32_t* pk = c.packed + b * block_stride;
          const int co0 = b * kBlock;
          if (n == 48) {
            if (prefetch)
              tile<true, true, 3>(c, in, in_plane, pk, op, of, co0, m0, m1, m2);
            else
              tile<false, true, 3>(c, in, in_plane, pk, op, of, co0, m0, m1, m2);
          } else if (n > 32) {
            tile<false, false, 3>(c, in, in_plane, pk, op, of, co0, m0, m1, m2);
          } else if (n > 16) {
            tile<false, false, 2>(c, in, in_plane, pk, op, of, co0, m0, m1, m2);
          } else {
            tile<false, false, 1>(c, in, in_plane, pk, op, of, co0, m0, m1, m2);
          }
        }
      }
    }
}

namespace {

// The two fp32 halves of 16 pair words: channels 2p (low) and 2p + 1 (high).
inline __m512 low_half(__m512i w) { return _mm512_castsi512_ps(_mm512_slli_epi32(w, 16)); }
inline __m512 high_half(__m512i w) {
  return _mm512_castsi512_ps(_mm512_and_si512(w, _mm512_set1_epi32(int(0xFFFF0000u))));
}

}  // namespace

void winograd_input_bf16_avx512(const uint32_t* in, size_t in_plane, size_t row_gap, int pairs, int width,
                                uint32_t* v, size_t v_plane, size_t v_stride) {
  for (int p = 0; p < pairs; ++p) {
    const uint32_t* r = in + size_t(p) * in_plane;
    uint32_t* out = v + size_t(p) * v_plane;
    for (int x = 0; x < width; x += 16) {
      const __mmask16 m = lanes(width - x);
      __m512i d[4];
      for (int k = 0; k < 4; ++k) d[k] = _mm512_maskz_loadu_epi32(m, r + size_t(k) * row_gap + x);
      // The next pair plane's line of each row: a row's part is a few lines, too short a
      // stream for the hardware prefetcher (prefetches never fault).
      for (int k = 0; k < 4; ++k)
        _mm_prefetch(reinterpret_cast<const char*>(r + in_plane + size_t(k) * row_gap + x), _MM_HINT_T0);
      __m512 lo[4], hi[4];
      for (int k = 0; k < 4; ++k) lo[k] = low_half(d[k]), hi[k] = high_half(d[k]);
      const __m512 vlo[4] = {_mm512_sub_ps(lo[0], lo[2]), _mm512_add_ps(lo[1], lo[2]), _mm512_sub_ps(lo[2], lo[1]),
                             _mm512_sub_ps(lo[1], lo[3])};
      const __m512 vhi[4] = {_mm512_sub_ps(hi[0], hi[2]), _mm512_add_ps(hi[1], hi[2]), _mm512_sub_ps(hi[2], hi[1]),
                             _mm512_sub_ps(hi[1], hi[3])};
      for (int i = 0; i < 4; ++i) _mm512_mask_storeu_epi32(out + size_t(i) * v_stride + x, m, pair_words(vlo[i], vhi[i]));
    }
  }
}

void winograd_output_bf16_avx512(const WinogradOutputBf16& o) {
  const __m512 slope = _mm512_set1_ps(o.slope);
  // Output rows of channel c at x: (y, y + d).
  auto rows = [&](int c, int x, __mmask16 m, __m512& y0, __m512& y1) {
    const float* base = o.m + size_t(c) * o.m_plane + x;
    const __m512 m0 = _mm512_maskz_loadu_ps(m, base), m1 = _mm512_maskz_loadu_ps(m, base + o.m_stride);
    const __m512 m2 = _mm512_maskz_loadu_ps(m, base + 2 * o.m_stride), m3 = _mm512_maskz_loadu_ps(m, base + 3 * o.m_stride);
    const float b = o.bias ? o.bias[c] : 0.0f;
    y0 = finish(_mm512_add_ps(_mm512_add_ps(m0, m1), m2), b, o.leaky, slope);
    y1 = finish(_mm512_sub_ps(_mm512_sub_ps(m1, m2), m3), b, o.leaky, slope);
  };
  for (int x = 0; x < o.width; x += 16) {
    const __mmask16 m = lanes(o.width - x);
    if (o.out_pairs) {
      for (int c = 0; c < o.channels; c += 2) {
        __m512 a0, a1, b0 = _mm512_setzero_ps(), b1 = b0;
        rows(c, x, m, a0, a1);
        if (c + 1 < o.channels) rows(c + 1, x, m, b0, b1);
        uint32_t* out = o.out_pairs + size_t(c / 2) * o.out_plane + x;
        _mm512_mask_storeu_epi32(out, m, pair_words(a0, b0));
        if (o.second_row) _mm512_mask_storeu_epi32(out + o.row_gap, m, pair_words(a1, b1));
      }
    } else {
      for (int c = 0; c < o.channels; ++c) {
        __m512 y0, y1;
        rows(c, x, m, y0, y1);
        float* out = o.out_floats + size_t(c) * o.out_plane + x;
        _mm512_mask_storeu_ps(out, m, y0);
        if (o.second_row) _mm512_mask_storeu_ps(out + o.row_gap, m, y1);
      }
    }
  }
}

}  // namespace st::kernel

#pragma GCC pop_options
#endif
