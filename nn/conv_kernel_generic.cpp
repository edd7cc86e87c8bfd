// SPDX-License-Identifier: MIT
// The generic kernels behind conv_kernel.h, for CPUs without AVX-512 (nn/simd.h): GCC vector
// extensions of 8 floats, which the compiler maps onto whatever the build targets (AVX2 + FMA
// under -march=native on such a machine, SSE2 pairs on baseline x86-64, NEON on Arm).
//
// This file is compiled with -ffp-contract=fast (nn/CMakeLists.txt): every `acc += w * x`
// becomes one fused multiply-add where the target has it, in the AVX-512 kernel's order (over
// input channels, then taps), so the forward pass gives the AVX-512 kernel's bits; the weight
// gradient sums in another order and agrees to rounding.
#include <algorithm>
#include <cstring>
#include <iterator>
#include <vector>

#include "nn/conv_kernel_paths.h"

namespace st::kernel {

namespace {

typedef float v8f __attribute__((vector_size(32)));
constexpr int kLanes = 8;

inline v8f load(const float* p) {
  v8f v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store(float* p, v8f v) { std::memcpy(p, &v, sizeof v); }

inline float activate(const DirectConv& c, float acc, int co) {
  float y = acc + (c.bias ? c.bias[co] : 0.0f);
  return c.leaky && !(y > 0.0f) ? y * c.slope : y;
}

// ---------------------------------------------------------------------------------------------
// Forward: kRows output channels x kVectors vectors of 8 pixels of one output row per register
// tile, sized so that the accumulators, the tile's input vectors and one broadcast weight fit
// the target's vector registers (a spilled accumulator turns every FMA on it into a load, an
// FMA and a store). A packed block of 8 channels is one tile where there are 32 registers
// (AVX-512, NEON), two tiles of 4 channels x 3 vectors where there are 16 (AVX2).

#if defined(__AVX512F__) || defined(__aarch64__)
constexpr int kRows = 8, kVectors = 2;
#else
constexpr int kRows = 4, kVectors = 3;
#endif
static_assert(kPackedBlock % kRows == 0);

// Rows [0, rows) of a tile of V vectors: w points at the tile's first channel in its packed
// block, out at that channel's output row.
template <int V>
void tile(const DirectConv& c, const float* in, const float* w, float* out, int co0, int rows) {
  v8f acc[kRows][V] = {};
  for (int ci = 0; ci < c.in_channels; ++ci) {
    const float* base = in + size_t(ci) * c.in_plane;
    for (int t = 0; t < c.tap_count; ++t, w += kPackedBlock) {
      const float* p = base + c.taps[t];
      v8f x[V];
#pragma GCC unroll 4
      for (int v = 0; v < V; ++v) x[v] = load(p + kLanes * v);
#pragma GCC unroll 8
      for (int j = 0; j < kRows; ++j) {
        const float wj = w[j];
#pragma GCC unroll 4
        for (int v = 0; v < V; ++v) acc[j][v] += wj * x[v];
      }
    }
  }
  for (int j = 0; j < rows; ++j) {
    float* o = out + size_t(j) * c.out_plane;
    const float bias = c.bias ? c.bias[co0 + j] : 0.0f;
    for (int v = 0; v < V; ++v) {
      v8f y = acc[j][v] + bias;
      if (c.leaky) y = y > 0.0f ? y : y * c.slope;
      store(o + kLanes * v, y);
    }
  }
}

// The n < 8 pixels of a row narrower than a vector, one at a time, in the same order of summation.
void tail(const DirectConv& c, const float* in, const float* w0, float* out, int co0, int rows, int n) {
  for (int x = 0; x < n; ++x)
    for (int j = 0; j < rows; ++j) {
      float acc = 0.0f;
      const float* w = w0 + j;
      for (int ci = 0; ci < c.in_channels; ++ci) {
        const float* base = in + size_t(ci) * c.in_plane + x;
        for (int t = 0; t < c.tap_count; ++t, w += kPackedBlock) acc += *w * base[c.taps[t]];
      }
      out[size_t(j) * c.out_plane + x] = activate(c, acc, co0 + j);
    }
}

// ---------------------------------------------------------------------------------------------
// Weight gradient, channel lanes (>= 8 output channels): a segment of the gradient transposed
// to pixel-major, then tiles of V channel vectors x KW (ci, tap) columns whose accumulators are
// the weight gradients themselves, parked in memory between segments.

constexpr int kSegment = 128;  // pixels per transposed gradient segment
constexpr int kCols = 6;       // (ci, tap) columns per register tile

template <int V, int KW>
void channel_tile(const float* gt, int cop, const float* const* cols, int n, float* park, size_t park_pitch) {
  v8f acc[V][KW];
#pragma GCC unroll 2
  for (int v = 0; v < V; ++v)
#pragma GCC unroll 6
    for (int j = 0; j < KW; ++j) acc[v][j] = load(park + v * park_pitch + kLanes * j);
  for (int p = 0; p < n; ++p, gt += cop) {
    v8f g[V];
#pragma GCC unroll 2
    for (int v = 0; v < V; ++v) g[v] = load(gt + kLanes * v);
#pragma GCC unroll 6
    for (int j = 0; j < KW; ++j) {
      const float x = cols[j][p];
#pragma GCC unroll 2
      for (int v = 0; v < V; ++v) acc[v][j] += g[v] * x;
    }
  }
#pragma GCC unroll 2
  for (int v = 0; v < V; ++v)
#pragma GCC unroll 6
    for (int j = 0; j < KW; ++j) store(park + v * park_pitch + kLanes * j, acc[v][j]);
}

using ChannelTile = void (*)(const float*, int, const float* const*, int, float*, size_t);
constexpr ChannelTile kChannelTiles[2][kCols] = {
    {channel_tile<1, 1>, channel_tile<1, 2>, channel_tile<1, 3>, channel_tile<1, 4>, channel_tile<1, 5>,
     channel_tile<1, 6>},
    {channel_tile<2, 1>, channel_tile<2, 2>, channel_tile<2, 3>, channel_tile<2, 4>, channel_tile<2, 5>,
     channel_tile<2, 6>}};

void weight_grad_channel_lanes(const WeightGrad& a, int row0, int row1, float* dw) {
  const int cop = (a.out_channels + kLanes - 1) / kLanes * kLanes, vectors = cop / kLanes;
  const int k_total = a.in_channels * a.tap_count;
  const size_t park_pitch = size_t(k_total) * kLanes;  // vector (u, k) at park + u * pitch + 8 k
  thread_local std::vector<float> park, gt;
  park.assign(size_t(vectors) * park_pitch, 0.0f);
  gt.resize(size_t(kSegment) * cop);
  std::vector<size_t> col_offset(static_cast<size_t>(k_total));
  for (int k = 0; k < k_total; ++k) col_offset[size_t(k)] = size_t(k / a.tap_count) * a.in_plane + a.taps[k % a.tap_count];
  std::vector<const float*> col(static_cast<size_t>(k_total));
  for (int r = row0; r < row1; ++r)
    for (int x0 = 0; x0 < a.width; x0 += kSegment) {
      const int n = std::min(kSegment, a.width - x0);
      for (int co = 0; co < cop; ++co) {
        const float* g = a.grad + size_t(co) * a.grad_plane + size_t(r) * a.grad_row + x0;
        for (int p = 0; p < n; ++p) gt[size_t(p) * cop + co] = co < a.out_channels ? g[p] : 0.0f;
      }
      const float* in = a.input + size_t(r) * a.in_row + x0;
      for (int k = 0; k < k_total; ++k) col[size_t(k)] = in + col_offset[size_t(k)];
      for (int k0 = 0; k0 < k_total; k0 += kCols) {
        const int kw = std::min(kCols, k_total - k0);
        for (int u = 0; u < vectors; u += 2) {
          const int v = std::min(2, vectors - u);
          kChannelTiles[v - 1][kw - 1](gt.data() + kLanes * u, cop, col.data() + k0, n,
                                       park.data() + size_t(u) * park_pitch + size_t(k0) * kLanes, park_pitch);
        }
      }
    }
  for (int co = 0; co < a.out_channels; ++co)
    for (int k = 0; k < k_total; ++k)
      dw[size_t(co) * k_total + k] = park[size_t(co / kLanes) * park_pitch + size_t(k) * kLanes + co % kLanes];
}

// Weight gradient, pixel lanes (< 8 output channels: the output layer): one dot product over
// the pixels per (co, column), in 8 lanes summed in order at the end.
void weight_grad_pixel_lanes(const WeightGrad& a, int row0, int row1, float* dw) {
  const int k_total = a.in_channels * a.tap_count;
  for (int co = 0; co < a.out_channels; ++co)
    for (int k = 0; k < k_total; ++k) {
      const float* g = a.grad + size_t(co) * a.grad_plane;
      const float* x = a.input + size_t(k / a.tap_count) * a.in_plane + a.taps[k % a.tap_count];
      v8f s = {};
      float rest = 0.0f;
      for (int r = row0; r < row1; ++r) {
        const float* gr = g + size_t(r) * a.grad_row;
        const float* xr = x + size_t(r) * a.in_row;
        int p = 0;
        for (; p + kLanes <= a.width; p += kLanes) s += load(gr + p) * load(xr + p);
        for (; p < a.width; ++p) rest += gr[p] * xr[p];
      }
      float sum = rest;
      for (int l = 0; l < kLanes; ++l) sum += s[l];
      dw[size_t(co) * k_total + k] = sum;
    }
}

}  // namespace

void direct_conv_rows_generic(const DirectConv& c, int row0, int row1) {
  using Tile = void (*)(const DirectConv&, const float*, const float*, float*, int, int);
  static constexpr Tile kTiles[] = {tile<1>, tile<2>, tile<3>};
  static_assert(kVectors <= int(std::size(kTiles)));
  const int blocks = (c.out_channels + kPackedBlock - 1) / kPackedBlock;
  const size_t block_stride = size_t(c.in_channels) * c.tap_count * kPackedBlock;
  const int step = std::max(1, c.row_step);
  constexpr int kTile = kVectors * kLanes;
  for (int phase = 0; phase < step; ++phase)
    for (int r = row0 + phase; r < row1; r += step) {
      const float* in_row = c.input + size_t(r) * c.in_row;
      float* out_row = c.output + size_t(r) * c.out_row;
      for (int x0 = 0; x0 < c.width; x0 += kTile) {
        // A row's last tile ends at the row's end: where the width is no multiple of 8 its
        // vectors start earlier and recompute a few pixels of the tile before it (the same sums
        // in the same order, so the same bits) rather than leave them to the scalar tail.
        const int n = std::min(kTile, c.width - x0), full = n / kLanes, rest = n % kLanes;
        const bool shift = rest > 0 && c.width >= (full + 1) * kLanes;
        for (int b = 0; b < blocks; ++b)
          for (int j0 = 0; j0 < kPackedBlock; j0 += kRows) {
            const int co0 = b * kPackedBlock + j0, rows = std::min(kRows, c.out_channels - co0);
            if (rows <= 0) break;
            const float* w = c.packed + b * block_stride + j0;
            float* o = out_row + size_t(co0) * c.out_plane;
            if (shift) {
              const int x = c.width - (full + 1) * kLanes;
              kTiles[full](c, in_row + x, w, o + x, co0, rows);
              continue;
            }
            if (full > 0) kTiles[full - 1](c, in_row + x0, w, o + x0, co0, rows);
            if (rest == 0) continue;
            if (c.width >= kLanes)
              kTiles[0](c, in_row + c.width - kLanes, w, o + c.width - kLanes, co0, rows);
            else
              tail(c, in_row + x0, w, o + x0, co0, rows, n);
          }
      }
    }
}

void weight_grad_rows_generic(const WeightGrad& a, int row0, int row1, float* dw) {
  if (a.out_channels >= kLanes)
    weight_grad_channel_lanes(a, row0, row1, dw);
  else
    weight_grad_pixel_lanes(a, row0, row1, dw);
}

void leaky_backward_generic(const float* g, const float* y, float slope, size_t n, float* out) {
  for (size_t i = 0; i < n; ++i) out[i] = y[i] > 0 ? g[i] : g[i] * slope;
}

}  // namespace st::kernel
