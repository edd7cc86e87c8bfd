// SPDX-License-Identifier: MIT
// Weight gradient of the stride-1 direct convolution (conv_kernel.h, weight_grad_rows): the
// product of the output gradient (Cout x pixels) with the input's (ci, tap) columns
// (pixels x Cin*taps), reduced over pixels. Two kernels:
//
// - channel lanes (Cout >= 16: every layer but the output layer): a segment of up to 128 pixels
//   of the gradient is transposed into a pixel-major buffer (48 channels x 128 pixels = 24 KB,
//   stays in L1), then each register tile holds 48 output channels (3 vectors) x 8 columns: per
//   pixel, 3 gradient loads and 8 broadcasts of input values feed 24 FMAs. The accumulators are
//   the weight gradients themselves (no horizontal sums); they are parked in memory between
//   segments. The pixel-lane kernel's 6 columns per tile streamed 24 KB of input from L2 per
//   1536 FMAs (L2-bound); this one, whose gradient operands stay in L1, is the faster on the
//   3x3 layers and on the 1x1 layers (gradient from the one-pass backward's buffer) alike
//   (bench_nn_speed times the training steps, per layer with ST_NN_TRAIN_LAYERS=1).
// - pixel lanes (Cout < 16: the output layer, the discriminator's logits): 4 output channels x
//   6 columns of 16-pixel partial sums, summed across lanes at the end.
// Compiled for AVX-512 whatever the build's target, and run only where the CPU has it
// (nn/simd.h); the generic kernel is in conv_kernel_generic.cpp.
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>

#include <algorithm>
#include <vector>

#include "nn/conv_kernel_paths.h"

// After the includes: only this file's own functions are compiled for AVX-512.
#pragma GCC push_options
#pragma GCC target("avx512f,avx512vl,avx512bw,avx512dq,fma")

namespace st::kernel {

namespace {

struct alignas(64) Line { float v[16]; };  // makes a buffer of floats 64-byte aligned

inline float hsum(__m512 v) {  // fixed lane order
  alignas(64) float l[16];
  _mm512_store_ps(l, v);
  float s = 0;
  for (float x : l) s += x;
  return s;
}

__mmask16 lanes(int n) { return n <= 0 ? 0 : n >= 16 ? 0xFFFF : __mmask16((1u << n) - 1u); }

// ---------------------------------------------------------------------------------------------
// Channel lanes.

constexpr int kSegment = 128;  // pixels per transposed gradient segment
constexpr int kCols = 8;       // (ci, tap) columns per register tile

// In-register transpose of 16 vectors (row i, lane j) -> (row j, lane i): pairs of floats,
// then pairs of pairs, then 128-bit lanes twice. Unpacks and shuffles are the zero-masked forms
// with a full mask (same speed): GCC 12's plain forms warn of an uninitialised operand.
inline void transpose16(__m512 (&r)[16]) {
  constexpr __mmask16 all = 0xFFFF;
  constexpr __mmask8 all8 = 0xFF;
  __m512 t[16];
  for (int i = 0; i < 8; ++i) {
    t[2 * i] = _mm512_maskz_unpacklo_ps(all, r[2 * i], r[2 * i + 1]);
    t[2 * i + 1] = _mm512_maskz_unpackhi_ps(all, r[2 * i], r[2 * i + 1]);
  }
  for (int q = 0; q < 4; ++q) {
    const __m512d a = _mm512_castps_pd(t[4 * q]), b = _mm512_castps_pd(t[4 * q + 1]),
                  c = _mm512_castps_pd(t[4 * q + 2]), d = _mm512_castps_pd(t[4 * q + 3]);
    r[4 * q] = _mm512_castpd_ps(_mm512_maskz_unpacklo_pd(all8, a, c));
    r[4 * q + 1] = _mm512_castpd_ps(_mm512_maskz_unpackhi_pd(all8, a, c));
    r[4 * q + 2] = _mm512_castpd_ps(_mm512_maskz_unpacklo_pd(all8, b, d));
    r[4 * q + 3] = _mm512_castpd_ps(_mm512_maskz_unpackhi_pd(all8, b, d));
  }
  // r[4q + s] now holds, in 128-bit lane L, column 4L + s of rows 4q .. 4q+3.
  for (int s = 0; s < 4; ++s) {
    t[s] = _mm512_maskz_shuffle_f32x4(all, r[s], r[4 + s], 0x88);
    t[4 + s] = _mm512_maskz_shuffle_f32x4(all, r[s], r[4 + s], 0xdd);
    t[8 + s] = _mm512_maskz_shuffle_f32x4(all, r[8 + s], r[12 + s], 0x88);
    t[12 + s] = _mm512_maskz_shuffle_f32x4(all, r[8 + s], r[12 + s], 0xdd);
  }
  for (int s = 0; s < 4; ++s) {
    r[s] = _mm512_maskz_shuffle_f32x4(all, t[s], t[8 + s], 0x88);
    r[8 + s] = _mm512_maskz_shuffle_f32x4(all, t[s], t[8 + s], 0xdd);
    r[4 + s] = _mm512_maskz_shuffle_f32x4(all, t[4 + s], t[12 + s], 0x88);
    r[12 + s] = _mm512_maskz_shuffle_f32x4(all, t[4 + s], t[12 + s], 0xdd);
  }
}

// Gradient pixels [0, n) of one row segment -> gt[p * cop + co], channels >= out_channels zero.
// Pixels up to n rounded to 16 are written (zeros past n), so gt holds whole blocks.
void transpose_segment(const WeightGrad& a, const float* g, int n, int cop, float* gt) {
  for (int c0 = 0; c0 < cop; c0 += 16)
    for (int p0 = 0; p0 < n; p0 += 16) {
      const __mmask16 m = lanes(n - p0);
      __m512 r[16];
      for (int i = 0; i < 16; ++i)
        r[i] = c0 + i < a.out_channels ? _mm512_maskz_loadu_ps(m, g + size_t(c0 + i) * a.grad_plane + p0)
                                       : _mm512_setzero_ps();
      transpose16(r);
      for (int j = 0; j < 16; ++j) _mm512_store_ps(gt + size_t(p0 + j) * cop + c0, r[j]);
    }
}

// V channel vectors x KW columns over pixels [0, n): acc[v][j] += gt[p][16v..] * x_j[p].
// park holds the accumulators between segments: vector (v, j) at park + v * park_pitch + 16 j.
template <int V, int KW>
void channel_tile(const float* gt, int cop, const float* const* cols, int n, float* park, size_t park_pitch) {
  __m512 acc[V][KW];
  const float* x[KW];
#pragma GCC unroll 8
  for (int j = 0; j < KW; ++j) x[j] = cols[j];
#pragma GCC unroll 3
  for (int v = 0; v < V; ++v)
#pragma GCC unroll 8
    for (int j = 0; j < KW; ++j) acc[v][j] = _mm512_load_ps(park + v * park_pitch + 16 * j);
  for (int p = 0; p < n; ++p, gt += cop) {
    __m512 g[V];
#pragma GCC unroll 3
    for (int v = 0; v < V; ++v) g[v] = _mm512_load_ps(gt + 16 * v);
#pragma GCC unroll 8
    for (int j = 0; j < KW; ++j) {
      const __m512 xb = _mm512_set1_ps(x[j][p]);
#pragma GCC unroll 3
      for (int v = 0; v < V; ++v) acc[v][j] = _mm512_fmadd_ps(g[v], xb, acc[v][j]);
    }
  }
#pragma GCC unroll 3
  for (int v = 0; v < V; ++v)
#pragma GCC unroll 8
    for (int j = 0; j < KW; ++j) _mm512_store_ps(park + v * park_pitch + 16 * j, acc[v][j]);
}

using ChannelTile = void (*)(const float*, int, const float* const*, int, float*, size_t);

#define ST_TILE_ROW(V) \
  {channel_tile<V, 1>, channel_tile<V, 2>, channel_tile<V, 3>, channel_tile<V, 4>, \
   channel_tile<V, 5>, channel_tile<V, 6>, channel_tile<V, 7>, channel_tile<V, 8>}
constexpr ChannelTile kChannelTiles[3][kCols] = {ST_TILE_ROW(1), ST_TILE_ROW(2), ST_TILE_ROW(3)};
#undef ST_TILE_ROW

void weight_grad_channel_lanes(const WeightGrad& a, int row0, int row1, float* dw) {
  const int cop = (a.out_channels + 15) / 16 * 16, vectors = cop / 16;
  const int k_total = a.in_channels * a.tap_count;
  const int tiles = (k_total + kCols - 1) / kCols, k_pad = tiles * kCols;
  // park: vector (co vector u, column k) at (u * k_pad + k) * 16.
  thread_local std::vector<Line> park, segment;
  park.assign(size_t(vectors) * k_pad, Line{});
  if (segment.size() < size_t(kSegment) * vectors) segment.resize(size_t(kSegment) * vectors);
  float* gt = segment.data()->v;
  float* pk = park.data()->v;
  const size_t park_pitch = size_t(k_pad) * 16;
  thread_local std::vector<size_t> col_offset;  // of column k from the segment's first pixel
  col_offset.resize(k_total);
  for (int k = 0; k < k_total; ++k) col_offset[k] = size_t(k / a.tap_count) * a.in_plane + a.taps[k % a.tap_count];
  std::vector<const float*> col(k_pad);
  // The next segment's gradient and its input row under the kernel's last row (the only one
  // the previous segments have not brought in, when segments step down the rows) are
  // prefetched into L2 a few lines per tile (their data was just written by the passes before,
  // and sits in L3), so the next segment starts on data already in L2.
  const int last_tap = a.taps[a.tap_count - 1];
  const size_t last_row = a.in_row ? size_t(last_tap) / a.in_row * a.in_row : 0;
  const size_t last_extent = size_t(last_tap) - last_row;
  thread_local std::vector<const char*> ahead;
  auto plan_prefetch = [&](int r, int x0) {
    ahead.clear();
    const int n = std::min(kSegment, a.width - x0);
    auto lines = [&](const float* p, size_t count) {
      for (const char *c = reinterpret_cast<const char*>(p), *e = reinterpret_cast<const char*>(p + count); c < e;
           c += 64)
        ahead.push_back(c);
    };
    for (int co = 0; co < a.out_channels; ++co) lines(a.grad + co * a.grad_plane + size_t(r) * a.grad_row + x0, n);
    for (int ci = 0; ci < a.in_channels; ++ci)
      lines(a.input + ci * a.in_plane + size_t(r) * a.in_row + last_row + x0, n + last_extent);
  };
  for (int r = row0; r < row1; ++r)
    for (int x0 = 0; x0 < a.width; x0 += kSegment) {
      const int n = std::min(kSegment, a.width - x0);
      transpose_segment(a, a.grad + size_t(r) * a.grad_row + x0, n, cop, gt);
      const float* in = a.input + size_t(r) * a.in_row + x0;
      for (int k = 0; k < k_total; ++k) col[k] = in + col_offset[k];
      ahead.clear();
      if (x0 + kSegment < a.width)
        plan_prefetch(r, x0 + kSegment);
      else if (r + 1 < row1)
        plan_prefetch(r + 1, 0);
      const size_t per_tile = (ahead.size() + tiles - 1) / tiles;
      for (int t = 0; t < tiles; ++t) {
        for (size_t i = t * per_tile, e = std::min(ahead.size(), i + per_tile); i < e; ++i)
          _mm_prefetch(ahead[i], _MM_HINT_T1);
        const int kw = std::min(kCols, k_total - t * kCols);
        for (int u = 0; u < vectors; u += 3) {
          const int v = std::min(3, vectors - u);
          kChannelTiles[v - 1][kw - 1](gt + 16 * u, cop, col.data() + t * kCols, n,
                                       pk + size_t(u) * park_pitch + size_t(t) * kCols * 16, park_pitch);
        }
      }
    }
  for (int co = 0; co < a.out_channels; ++co)
    for (int k = 0; k < k_total; ++k) dw[size_t(co) * k_total + k] = pk[(size_t(co / 16) * k_pad + k) * 16 + co % 16];
}

// ---------------------------------------------------------------------------------------------
// Pixel lanes.

// 4 output channels x 6 (channel, tap) columns, 24 accumulators of 16 pixel lanes each,
// loaded from and stored back to `acc` (24 vectors) around one chunk of pixels.
#define ST_WG_ACC(i)                                                                                        \
  __m512 s##i##0 = _mm512_load_ps(acc + (i * 6 + 0) * 16), s##i##1 = _mm512_load_ps(acc + (i * 6 + 1) * 16), \
         s##i##2 = _mm512_load_ps(acc + (i * 6 + 2) * 16), s##i##3 = _mm512_load_ps(acc + (i * 6 + 3) * 16), \
         s##i##4 = _mm512_load_ps(acc + (i * 6 + 4) * 16), s##i##5 = _mm512_load_ps(acc + (i * 6 + 5) * 16);
#define ST_WG_FMA(i)                                                                                       \
  {                                                                                                        \
    const __m512 g = LOAD(gp[i] + off_g);                                                                  \
    s##i##0 = _mm512_fmadd_ps(g, x0, s##i##0);                                                             \
    s##i##1 = _mm512_fmadd_ps(g, x1, s##i##1);                                                             \
    s##i##2 = _mm512_fmadd_ps(g, x2, s##i##2);                                                             \
    s##i##3 = _mm512_fmadd_ps(g, x3, s##i##3);                                                             \
    s##i##4 = _mm512_fmadd_ps(g, x4, s##i##4);                                                             \
    s##i##5 = _mm512_fmadd_ps(g, x5, s##i##5);                                                             \
  }
#define ST_WG_OUT(i)                                \
  _mm512_store_ps(acc + (i * 6 + 0) * 16, s##i##0); \
  _mm512_store_ps(acc + (i * 6 + 1) * 16, s##i##1); \
  _mm512_store_ps(acc + (i * 6 + 2) * 16, s##i##2); \
  _mm512_store_ps(acc + (i * 6 + 3) * 16, s##i##3); \
  _mm512_store_ps(acc + (i * 6 + 4) * 16, s##i##4); \
  _mm512_store_ps(acc + (i * 6 + 5) * 16, s##i##5);

// Pixels [x0, x1) of rows [row0, row1).
void weight_grad_tile(const WeightGrad& a, const float* const* gp, const float* const* xp, int row0, int row1, int x0,
                      int x1, float* acc) {
  ST_WG_ACC(0) ST_WG_ACC(1) ST_WG_ACC(2) ST_WG_ACC(3)
  // Full vectors load unmasked (a masked load costs an extra uop on the FMA ports); only the
  // run's last partial vector uses a mask.
  const int full = x0 + (x1 - x0) / 16 * 16;
  const __mmask16 m = lanes(x1 - full);
  for (int r = row0; r < row1; ++r) {
    const size_t row_g = size_t(r) * a.grad_row, row_x = size_t(r) * a.in_row;
#define LOAD(p) _mm512_loadu_ps(p)
    for (int x = x0; x < full; x += 16) {
      const size_t off_g = row_g + x, off_x = row_x + x;
      const __m512 x0 = LOAD(xp[0] + off_x), x1 = LOAD(xp[1] + off_x), x2 = LOAD(xp[2] + off_x),
                   x3 = LOAD(xp[3] + off_x), x4 = LOAD(xp[4] + off_x), x5 = LOAD(xp[5] + off_x);
      ST_WG_FMA(0) ST_WG_FMA(1) ST_WG_FMA(2) ST_WG_FMA(3)
    }
#undef LOAD
#define LOAD(p) _mm512_maskz_loadu_ps(m, p)
    if (full < x1) {
      const size_t off_g = row_g + full, off_x = row_x + full;
      const __m512 x0 = LOAD(xp[0] + off_x), x1 = LOAD(xp[1] + off_x), x2 = LOAD(xp[2] + off_x),
                   x3 = LOAD(xp[3] + off_x), x4 = LOAD(xp[4] + off_x), x5 = LOAD(xp[5] + off_x);
      ST_WG_FMA(0) ST_WG_FMA(1) ST_WG_FMA(2) ST_WG_FMA(3)
    }
#undef LOAD
  }
  ST_WG_OUT(0) ST_WG_OUT(1) ST_WG_OUT(2) ST_WG_OUT(3)
}

#undef ST_WG_ACC
#undef ST_WG_FMA
#undef ST_WG_OUT

// Remainder channels / columns: one accumulator per (co, k).
void weight_grad_single(const WeightGrad& a, const float* gp, const float* xp, int row0, int row1, float* out) {
  __m512 s = _mm512_setzero_ps();
  for (int r = row0; r < row1; ++r)
    for (int x = 0; x < a.width; x += 16) {
      const __mmask16 m = lanes(a.width - x);
      s = _mm512_fmadd_ps(_mm512_maskz_loadu_ps(m, gp + size_t(r) * a.grad_row + x),
                          _mm512_maskz_loadu_ps(m, xp + size_t(r) * a.in_row + x), s);
    }
  *out = hsum(s);
}

void weight_grad_pixel_lanes(const WeightGrad& a, int row0, int row1, float* dw) {
  const int k_total = a.in_channels * a.tap_count;
  auto x_ptr = [&](int k) { return a.input + size_t(k / a.tap_count) * a.in_plane + a.taps[k % a.tap_count]; };
  auto g_ptr = [&](int co) { return a.grad + size_t(co) * a.grad_plane; };
  const int co_full = a.out_channels / 4 * 4, k_full = k_total / 6 * 6;
  const int co_blocks = co_full / 4, k_blocks = k_full / 6;
  // Pixels in chunks of ~1024, every tile per chunk: a chunk of 4 gradient channels (16 KB)
  // then stays in L1 while the tiles sweep all Cin*taps columns past it, instead of streaming
  // from L2 once per column group. The lane accumulators live in `acc` between chunks (exact
  // float round trips: the same bits as one pass) and are summed across lanes once at the end.
  // Chunks of 512 or 2048 pixels did no better on the 3x3 backward.
  constexpr int kChunk = 1024;
  thread_local std::vector<Line> acc;
  acc.assign(size_t(co_blocks) * k_blocks * 24, Line{});
  const int chunk_w = std::min(a.width, kChunk), chunk_rows = std::max(1, kChunk / a.width);
  for (int r0 = row0; r0 < row1; r0 += chunk_rows) {
    const int r1 = std::min(row1, r0 + chunk_rows);
    for (int x0 = 0; x0 < a.width; x0 += chunk_w) {
      const int x1 = std::min(a.width, x0 + chunk_w);
      for (int cb = 0; cb < co_blocks; ++cb) {
        const int co0 = cb * 4;
        const float* gp[4] = {g_ptr(co0), g_ptr(co0 + 1), g_ptr(co0 + 2), g_ptr(co0 + 3)};
        for (int kb = 0; kb < k_blocks; ++kb) {
          const int k0 = kb * 6;
          const float* xp[6] = {x_ptr(k0), x_ptr(k0 + 1), x_ptr(k0 + 2), x_ptr(k0 + 3), x_ptr(k0 + 4), x_ptr(k0 + 5)};
          weight_grad_tile(a, gp, xp, r0, r1, x0, x1, acc[(size_t(cb) * k_blocks + kb) * 24].v);
        }
      }
    }
  }
  for (int cb = 0; cb < co_blocks; ++cb)
    for (int kb = 0; kb < k_blocks; ++kb)
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 6; ++j)
          dw[size_t(cb * 4 + i) * k_total + kb * 6 + j] =
              hsum(_mm512_load_ps(acc[(size_t(cb) * k_blocks + kb) * 24 + i * 6 + j].v));
  for (int co = 0; co < a.out_channels; ++co)
    for (int k = (co < co_full ? k_full : 0); k < k_total; ++k)
      weight_grad_single(a, g_ptr(co), x_ptr(k), row0, row1, dw + size_t(co) * k_total + k);
}

}  // namespace

void weight_grad_rows_avx512(const WeightGrad& a, int row0, int row1, float* dw) {
  if (a.out_channels >= 16)
    weight_grad_channel_lanes(a, row0, row1, dw);
  else
    weight_grad_pixel_lanes(a, row0, row1, dw);
}

}  // namespace st::kernel

#pragma GCC pop_options
#endif
