// SPDX-License-Identifier: MIT
// The forward direct convolution and the leaky-ReLU backward on every kernel path the CPU can
// run (nn/simd.h): each against a double-precision reference, and, where the CPU has AVX-512,
// the generic forward against the AVX-512 one bit for bit (both sum over input channels then
// taps with fused multiply-adds), and every path against that order itself, one std::fmaf at a
// time. Shapes reach full tiles, rows whose last tile is shifted back to end at the row's end,
// rows narrower than a vector, partial channel blocks, dilation and row pitches wider than the
// rows.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "nn/conv_kernel.h"
#include "nn/init.h"
#include "test_util.h"

namespace st {
namespace {

struct ForwardCase {
  int out_channels, in_channels, kernel, dilation, rows, width;
  bool leaky, bias;
};

struct ForwardData {
  std::vector<float> input, weights, packed, bias;
  std::vector<int> taps;
  kernel::DirectConv conv;
  size_t out_size = 0;
};

ForwardData make_forward(const ForwardCase& k) {
  ForwardData d;
  const int span = k.dilation * (k.kernel - 1) + 1;
  const int in_row = k.width + span - 1 + 3, in_rows = k.rows + span - 1;
  const size_t in_plane = size_t(in_row) * in_rows + 5;
  InitRng rng(11);
  d.input.resize(in_plane * k.in_channels);
  for (float& v : d.input) v = float(2 * rng.uniform() - 1);
  const int taps = k.kernel * k.kernel;
  d.weights.resize(size_t(k.out_channels) * k.in_channels * taps);
  for (float& v : d.weights) v = float(2 * rng.uniform() - 1);
  d.bias.resize(size_t(k.out_channels));
  for (float& v : d.bias) v = float(rng.uniform() - 0.5);
  for (int ky = 0; ky < k.kernel; ++ky)
    for (int kx = 0; kx < k.kernel; ++kx) d.taps.push_back(ky * k.dilation * in_row + kx * k.dilation);
  d.packed = kernel::pack_weights(d.weights.data(), k.out_channels, k.in_channels, taps);
  kernel::DirectConv& c = d.conv;
  c.input = d.input.data();
  c.in_plane = in_plane;
  c.in_row = size_t(in_row);
  c.in_channels = k.in_channels;
  c.taps = d.taps.data();
  c.tap_count = taps;
  c.packed = d.packed.data();
  c.out_channels = k.out_channels;
  c.out_row = size_t(k.width) + 2;
  c.out_plane = c.out_row * k.rows + 1;
  c.width = k.width;
  c.bias = k.bias ? d.bias.data() : nullptr;
  c.leaky = k.leaky;
  c.row_step = k.dilation;
  d.out_size = c.out_plane * k.out_channels;
  return d;
}

std::vector<float> run_forward(ForwardData& d, int rows) {
  std::vector<float> out(d.out_size, -7.0f);  // the pitch's padding must stay untouched
  d.conv.output = out.data();
  kernel::direct_conv_rows(d.conv, 0, rows);
  return out;
}

class ForwardKernelTest : public ::testing::TestWithParam<ForwardCase> {};

TEST_P(ForwardKernelTest, EveryPathMatchesTheDoubleReference) {
  const ForwardCase k = GetParam();
  ForwardData d = make_forward(k);
  for (kernel::Isa isa : test::runnable_isas()) {
    SCOPED_TRACE(kernel::isa_name(isa));
    const test::IsaScope scope(isa);
    const std::vector<float> out = run_forward(d, k.rows);
    for (int co = 0; co < k.out_channels; ++co)
      for (int r = 0; r < k.rows; ++r) {
        for (int x = 0; x < k.width; ++x) {
          double ref = k.bias ? d.bias[size_t(co)] : 0.0, mag = std::fabs(ref);
          for (int ci = 0; ci < k.in_channels; ++ci)
            for (int t = 0; t < d.conv.tap_count; ++t) {
              const double term = double(d.weights[(size_t(co) * k.in_channels + ci) * d.conv.tap_count + t]) *
                                  d.input[size_t(ci) * d.conv.in_plane + size_t(r) * d.conv.in_row + x + d.taps[size_t(t)]];
              ref += term;
              mag += std::fabs(term);
            }
          if (k.leaky && !(ref > 0)) ref *= d.conv.slope, mag *= d.conv.slope;
          ASSERT_NEAR(out[size_t(co) * d.conv.out_plane + size_t(r) * d.conv.out_row + x], ref, 1e-5 * mag + 1e-6)
              << "co " << co << " row " << r << " x " << x;
        }
        for (size_t x = size_t(k.width); x < d.conv.out_row && r + 1 < k.rows; ++x)
          ASSERT_EQ(out[size_t(co) * d.conv.out_plane + size_t(r) * d.conv.out_row + x], -7.0f) << "pitch padding";
      }
  }
}

// The bits every kernel path promises, where the CPU has FMA: per output, one fused
// multiply-add per (input channel, tap) in that order, then the bias, then the activation.
TEST_P(ForwardKernelTest, EveryPathSumsInTheStatedOrder) {
  if (!__builtin_cpu_supports("fma")) GTEST_SKIP() << "this CPU has no FMA";
  const ForwardCase k = GetParam();
  ForwardData d = make_forward(k);
  for (kernel::Isa isa : test::runnable_isas()) {
    SCOPED_TRACE(kernel::isa_name(isa));
    const test::IsaScope scope(isa);
    const std::vector<float> out = run_forward(d, k.rows);
    for (int co = 0; co < k.out_channels; ++co)
      for (int r = 0; r < k.rows; ++r)
        for (int x = 0; x < k.width; ++x) {
          float acc = 0.0f;
          for (int ci = 0; ci < k.in_channels; ++ci)
            for (int t = 0; t < d.conv.tap_count; ++t)
              acc = std::fmaf(d.weights[(size_t(co) * k.in_channels + ci) * d.conv.tap_count + t],
                              d.input[size_t(ci) * d.conv.in_plane + size_t(r) * d.conv.in_row + x + d.taps[size_t(t)]],
                              acc);
          float y = acc + (k.bias ? d.bias[size_t(co)] : 0.0f);
          if (k.leaky && !(y > 0)) y *= d.conv.slope;
          ASSERT_EQ(out[size_t(co) * d.conv.out_plane + size_t(r) * d.conv.out_row + x], y)
              << "co " << co << " row " << r << " x " << x;
        }
  }
}

TEST_P(ForwardKernelTest, GenericGivesTheAvx512Bits) {
  if (!kernel::cpu_has_avx512()) GTEST_SKIP() << "this CPU has no AVX-512: only the generic path runs";
  const ForwardCase k = GetParam();
  ForwardData d = make_forward(k);
  std::vector<float> generic, avx512;
  {
    const test::IsaScope scope(kernel::Isa::Generic);
    generic = run_forward(d, k.rows);
  }
  {
    const test::IsaScope scope(kernel::Isa::Avx512);
    avx512 = run_forward(d, k.rows);
  }
  ASSERT_EQ(std::memcmp(generic.data(), avx512.data(), generic.size() * sizeof(float)), 0);
}

const ForwardCase kForwardCases[] = {
    {48, 48, 3, 2, 3, 128, true, true},   // a hidden 3x3 layer on a training row
    {48, 200, 1, 1, 2, 96, true, false},  // the first layer: 1x1 over a long trace, no bias
    {48, 48, 3, 1, 2, 158, true, true},   // a training row 2 pixels narrower than its input: 6 over a vector
    {20, 5, 3, 1, 4, 37, false, false},   // partial channel block; a 5-pixel remainder
    {9, 3, 3, 8, 3, 25, true, true},      // dilation 8; a 1-pixel remainder
    {8, 4, 3, 1, 2, 12, true, true},      // one vector and 4 more, on a row of 12
    {8, 4, 3, 1, 2, 20, true, false},     // two vectors and 4 more, on a row of 20
    {3, 48, 1, 1, 2, 7, false, true},     // the output layer on a row narrower than a vector
};

INSTANTIATE_TEST_SUITE_P(Shapes, ForwardKernelTest, ::testing::ValuesIn(kForwardCases));

TEST(LeakyBackwardKernelTest, EveryPathPassesPositiveAndScalesTheRest) {
  const size_t n = 53;  // 3 vectors of 16 and a tail
  std::vector<float> g(n), y(n);
  InitRng rng(3);
  for (size_t i = 0; i < n; ++i) g[i] = float(2 * rng.uniform() - 1), y[i] = float(2 * rng.uniform() - 1);
  y[5] = 0.0f;   // zero is not positive
  y[6] = -0.0f;
  for (kernel::Isa isa : test::runnable_isas()) {
    SCOPED_TRACE(kernel::isa_name(isa));
    const test::IsaScope scope(isa);
    std::vector<float> out(n);
    kernel::leaky_backward(g.data(), y.data(), 0.2f, n, out.data());
    for (size_t i = 0; i < n; ++i) ASSERT_EQ(out[i], y[i] > 0 ? g[i] : g[i] * 0.2f) << i;
  }
}

TEST(KernelIsaTest, ForcingAvx512WithoutItIsRefused) {
  if (kernel::cpu_has_avx512()) {
    const test::IsaScope scope(kernel::Isa::Avx512);
    EXPECT_EQ(kernel::active_isa(), kernel::Isa::Avx512);
  } else {
    EXPECT_THROW(kernel::set_isa(kernel::Isa::Avx512), std::invalid_argument);
    EXPECT_EQ(kernel::active_isa(), kernel::Isa::Generic);
  }
}

}  // namespace
}  // namespace st
