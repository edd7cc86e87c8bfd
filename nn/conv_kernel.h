// SPDX-License-Identifier: MIT
// AVX-512 direct convolution for stride-1 layers over an input that needs no padding (the
// caller pads "same" inputs first). One register tile is 8 output channels x up to 48 pixels
// of one output row (24 accumulators); the reduction runs over input channels and kernel taps
// in a fixed order, so results are independent of threading.
//
// What made it fast (measured, single core, bench_nn_speed / issue 5): all channel blocks of a
// pixel tile run back to back (the tile's input is read from L2 once); rows are visited in
// dilation order (see DirectConv::row_step); full tiles load without masks and a row's narrow
// last tile uses only the vectors it needs; 1x1 layers with many input channels gather each
// tile's input into a dense buffer and prefetch the next; 3x3 layers on long rows prefetch two
// channels ahead. The weight gradient (conv_weight_grad.cpp) has its own kernels and notes.
//
//   out[co][r][x] = act(bias[co] + sum_ci sum_t w[co][ci][t] * in[ci][r * in_row + x + tap[t]])
#pragma once

#include <cstddef>
#include <vector>

namespace st::kernel {

/// Weights (Cout, Cin, taps) re-laid out as [Cout/8 blocks][Cin][taps][8], zero-padded to a
/// multiple of 8 output channels, so one tap's 8 weights are one 32-byte load.
std::vector<float> pack_weights(const float* weights, int out_channels, int in_channels, int taps);

struct DirectConv {
  const float* input = nullptr;  // channel 0, row 0 of the (padded) input
  size_t in_plane = 0;           // floats between input channels
  size_t in_row = 0;             // floats between input rows
  int in_channels = 0;
  const int* taps = nullptr;     // offset of each kernel tap, in floats, from the output position
  int tap_count = 0;
  const float* packed = nullptr;  // pack_weights() result
  int out_channels = 0;
  float* output = nullptr;       // channel 0, row 0
  size_t out_plane = 0;
  size_t out_row = 0;
  int width = 0;                 // output pixels per row
  const float* bias = nullptr;   // out_channels values or null
  bool leaky = false;
  float slope = 0.2f;
  /// Rows are visited in the order row0, row0+step, ..., then row0+1, ...: with step = the
  /// dilation, consecutive rows share two of their three input rows, which stay in L2.
  int row_step = 1;
};

/// Computes output rows [row0, row1).
void direct_conv_rows(const DirectConv& c, int row0, int row1);

/// Weight gradient of the same convolution over output rows [row0, row1):
///   dw[co][ci * taps + t] = sum_r sum_x grad[co][r * grad_row + x] * in[ci][r * in_row + x + tap[t]]
/// `dw` (Cout x Cin*taps) is overwritten. Summation order depends only on the shapes.
struct WeightGrad {
  const float* grad = nullptr;  // dL/d(pre-activation output), channel 0 row 0
  size_t grad_plane = 0, grad_row = 0;
  const float* input = nullptr;  // (padded) input, channel 0 row 0
  size_t in_plane = 0, in_row = 0;
  int in_channels = 0;
  const int* taps = nullptr;
  int tap_count = 0;
  int out_channels = 0;
  int width = 0;  // output pixels per row
};
void weight_grad_rows(const WeightGrad& a, int row0, int row1, float* dw);

/// Pixels per task of the 1x1 stride-1 layers (Conv2d and pointwise_chain_backward split
/// alike, so that their partial sums, and so their results, are the same bits).
constexpr size_t kPointwiseTaskPixels = 2048;

/// Sum in 8 independent double lanes (vectorisable, fixed order), then the lanes in order.
double sum_floats(const float* v, size_t n);

/// grad[i] += float(sum over tasks, in task order, of partials[task * size + i]) in double:
/// the fixed-order reduction of per-task weight gradients (parallel over blocks of i).
void add_partials(const float* partials, size_t tasks, size_t size, float* grad);

/// Leaky ReLU backward from the sign of the output: out[i] = y[i] > 0 ? g[i] : g[i] * slope.
void leaky_backward(const float* g, const float* y, float slope, size_t n, float* out);

/// Copies C planes of h x w into planes of ph x pw at offset (top, left), zero elsewhere.
void pad_planes(const float* src, int channels, int h, int w, float* dst, int ph, int pw, int top, int left);

/// pad_planes of one plane of leaky_backward(g, y, slope): the gradient before the activation,
/// written straight into its zero border (one pass instead of two).
void leaky_backward_padded(const float* g, const float* y, float slope, int h, int w, float* dst, int ph, int pw,
                           int top, int left);

}  // namespace st::kernel
