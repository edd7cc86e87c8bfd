// SPDX-License-Identifier: MIT
// kernel::weight_grad_rows against a double-precision reference, on every kernel path the CPU
// can run (nn/simd.h), on shapes that reach the channel-lane and pixel-lane kernels of each
// and their edges: partial channel vectors and column tiles, rows longer than one 128-pixel
// segment, padded row pitches.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "nn/conv_kernel.h"
#include "nn/init.h"
#include "test_util.h"

namespace st {
namespace {

struct WeightGradCase {
  int out_channels, in_channels, kernel, dilation, rows, width;
};

class WeightGradKernelTest : public ::testing::TestWithParam<WeightGradCase> {};

TEST_P(WeightGradKernelTest, MatchesDoubleReference) {
  const WeightGradCase k = GetParam();
  const int span = k.dilation * (k.kernel - 1) + 1;
  const int grad_row = k.width + 3;                          // pitches wider than the rows
  const int in_row = k.width + span - 1 + 5, in_rows = k.rows + span - 1;
  const size_t grad_plane = size_t(grad_row) * k.rows + 7, in_plane = size_t(in_row) * in_rows + 2;
  std::vector<float> grad(grad_plane * k.out_channels), input(in_plane * k.in_channels);
  InitRng rng(7);
  for (float& v : grad) v = float(2 * rng.uniform() - 1);
  for (float& v : input) v = float(2 * rng.uniform() - 1);
  std::vector<int> taps;
  for (int ky = 0; ky < k.kernel; ++ky)
    for (int kx = 0; kx < k.kernel; ++kx) taps.push_back(ky * k.dilation * in_row + kx * k.dilation);

  kernel::WeightGrad a;
  a.grad = grad.data();
  a.grad_plane = grad_plane;
  a.grad_row = size_t(grad_row);
  a.input = input.data();
  a.in_plane = in_plane;
  a.in_row = size_t(in_row);
  a.in_channels = k.in_channels;
  a.taps = taps.data();
  a.tap_count = int(taps.size());
  a.out_channels = k.out_channels;
  a.width = k.width;
  const int k_total = k.in_channels * a.tap_count;
  for (kernel::Isa isa : test::runnable_isas()) {
  SCOPED_TRACE(kernel::isa_name(isa));
  const test::IsaScope scope(isa);
  std::vector<float> dw(size_t(k.out_channels) * k_total, -1.0f);
  kernel::weight_grad_rows(a, 0, k.rows, dw.data());

  for (int co = 0; co < k.out_channels; ++co)
    for (int kk = 0; kk < k_total; ++kk) {
      const float* g = grad.data() + size_t(co) * grad_plane;
      const float* x = input.data() + size_t(kk / a.tap_count) * in_plane + taps[kk % a.tap_count];
      double ref = 0, mag = 0;
      for (int r = 0; r < k.rows; ++r)
        for (int p = 0; p < k.width; ++p) {
          const double term = double(g[size_t(r) * grad_row + p]) * x[size_t(r) * in_row + p];
          ref += term;
          mag += std::fabs(term);
        }
      ASSERT_NEAR(dw[size_t(co) * k_total + kk], ref, 1e-5 * mag + 1e-6) << "co " << co << " column " << kk;
    }
  }
}

const WeightGradCase kWeightGradCases[] = {
    {48, 48, 3, 2, 3, 130},  // the hidden 3x3 layers; two segments, the second 2 pixels wide
    {48, 48, 1, 1, 1, 300},  // a 1x1 layer's flat pixel run (no row pitch)
    {20, 5, 3, 1, 4, 37},    // a partial channel vector, 45 columns (last tile 5 wide)
    {50, 3, 3, 8, 2, 17},    // four channel vectors (3 + 1), dilation 8
    {16, 7, 3, 1, 5, 16},    // exactly one vector and one 16-pixel block
    {3, 48, 1, 1, 2, 70},    // the output layer: pixel lanes
    {5, 200, 1, 1, 1, 100},  // pixel lanes, 1x1 with many inputs
    {9, 4, 3, 1, 3, 33},     // pixel lanes with remainder channels and columns
};

INSTANTIATE_TEST_SUITE_P(Shapes, WeightGradKernelTest, ::testing::ValuesIn(kWeightGradCases));

}  // namespace
}  // namespace st
