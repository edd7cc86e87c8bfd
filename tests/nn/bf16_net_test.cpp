// SPDX-License-Identifier: MIT
// bf16 inference (nn/bf16_net.h, nn/conv_kernel_bf16.h): the rounding, the weight packing, the
// kernel against a scalar reference on the same bf16 operands, the first layer's conversion of
// fp32 input against the scalar one bit for bit, the network against fp32 inference, and the
// fall-back to fp32 where the CPU (or SHADETRACE_SIMD=generic) has no BF16. Kernel tests are
// skipped on a CPU without AVX-512 BF16.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <ostream>
#include <string>
#include <vector>

#include "nn/bf16_net.h"
#include "nn/conv_kernel_bf16.h"
#include "nn/init.h"
#include "nn/model.h"
#include "nn/parallel.h"
#include "test_util.h"

namespace st {
namespace {

float bits_to_float(uint32_t b) {
  float f;
  std::memcpy(&f, &b, sizeof f);
  return f;
}

#define SKIP_WITHOUT_BF16() \
  if (!kernel::bf16_available()) GTEST_SKIP() << "no AVX-512 BF16 on this CPU (or generic kernels forced)"

TEST(Bf16Rounding, NearestEvenAndSpecialValues) {
  EXPECT_EQ(kernel::to_bf16(1.0f), 0x3F80);
  EXPECT_EQ(kernel::to_bf16(-2.0f), 0xC000);
  // 1 + 2^-8 is halfway between 1 and 1 + 2^-7: ties go to the even mantissa (1).
  EXPECT_EQ(kernel::to_bf16(bits_to_float(0x3F808000u)), 0x3F80);
  // 1 + 3 * 2^-8: halfway, the even neighbour is 1 + 2^-6.
  EXPECT_EQ(kernel::to_bf16(bits_to_float(0x3F818000u)), 0x3F82);
  EXPECT_EQ(kernel::to_bf16(bits_to_float(0x3F808001u)), 0x3F81);  // just above halfway
  EXPECT_EQ(kernel::to_bf16(std::numeric_limits<float>::infinity()), 0x7F80);
  EXPECT_EQ(kernel::to_bf16(std::numeric_limits<float>::max()), 0x7F80);  // rounds up to Inf
  EXPECT_TRUE(std::isnan(kernel::from_bf16(kernel::to_bf16(std::nanf("")))));
  EXPECT_TRUE(std::isnan(kernel::from_bf16(kernel::to_bf16(bits_to_float(0x7F800001u)))));  // low-bit NaN stays NaN
  EXPECT_EQ(kernel::to_bf16(std::numeric_limits<float>::denorm_min()), 0x0000);
  EXPECT_EQ(kernel::to_bf16(-std::numeric_limits<float>::denorm_min()), 0x8000);
  for (float v : {0.0f, 0.5f, -3.25f, 1024.0f}) EXPECT_EQ(kernel::from_bf16(kernel::to_bf16(v)), v);
}

TEST(Bf16Packing, PairsOfInputChannelsPerOutputBlock) {
  // Cout 3 (one block, padded to 8), Cin 3 (two pairs, the second half-empty), 2 taps.
  std::vector<float> w(3 * 3 * 2);
  for (size_t i = 0; i < w.size(); ++i) w[i] = float(i + 1);
  const std::vector<uint32_t> packed = kernel::pack_weights_bf16(w.data(), 3, 3, 2);
  ASSERT_EQ(packed.size(), size_t(1 * 2 * 2 * 8));
  auto word = [&](int pair, int tap, int co) { return packed[(size_t(pair) * 2 + tap) * 8 + co]; };
  auto weight = [&](int co, int ci, int t) { return uint32_t(kernel::to_bf16(w[(co * 3 + ci) * 2 + t])); };
  for (int co = 0; co < 3; ++co)
    for (int t = 0; t < 2; ++t) {
      EXPECT_EQ(word(0, t, co), weight(co, 0, t) | weight(co, 1, t) << 16);
      EXPECT_EQ(word(1, t, co), weight(co, 2, t));  // channel 3 does not exist: zero high half
    }
  for (int co = 3; co < 8; ++co) EXPECT_EQ(word(0, 0, co), 0u);
}

TEST(Bf16Packing, PairPlanesRoundTrip) {
  const int channels = 5;
  const size_t plane = 7;
  std::vector<float> src(channels * plane);
  for (size_t i = 0; i < src.size(); ++i) src[i] = 0.25f * float(i) - 3;  // exact in bf16
  std::vector<uint32_t> pairs(kernel::channel_pairs(channels) * plane);
  kernel::pair_planes(src.data(), channels, plane, pairs.data());
  std::vector<float> back(src.size());
  kernel::unpair_planes(pairs.data(), channels, plane, back.data());
  EXPECT_EQ(back, src);
  for (size_t i = 0; i < plane; ++i) EXPECT_EQ(pairs[2 * plane + i] >> 16, 0u);  // channel 5's empty half
}

struct KernelCase {
  int out_channels, in_channels, kernel, dilation, rows, width;
  bool leaky, bias, pairs_out;
};

// "48x200_k1d1_1x100_pairs": the case's shape, for test names and failure messages.
std::string case_name(const KernelCase& k) {
  return std::to_string(k.out_channels) + "x" + std::to_string(k.in_channels) + "_k" + std::to_string(k.kernel) + "d" +
         std::to_string(k.dilation) + "_" + std::to_string(k.rows) + "x" + std::to_string(k.width) +
         (k.leaky ? "_leaky" : "") + (k.bias ? "_bias" : "") + (k.pairs_out ? "_pairs" : "_floats");
}
void PrintTo(const KernelCase& k, std::ostream* os) { *os << case_name(k); }

// The convolution on bf16 operands, summed in double; output rounded as the kernel stores it.
std::vector<float> reference(const KernelCase& k, const std::vector<float>& in, size_t in_plane, int in_row,
                             const std::vector<float>& w, const std::vector<float>& bias) {
  std::vector<float> out(size_t(k.out_channels) * k.rows * k.width);
  auto b16 = [](float v) { return double(kernel::from_bf16(kernel::to_bf16(v))); };
  for (int co = 0; co < k.out_channels; ++co)
    for (int r = 0; r < k.rows; ++r)
      for (int x = 0; x < k.width; ++x) {
        double s = 0;
        for (int ci = 0; ci < k.in_channels; ++ci)
          for (int ky = 0; ky < k.kernel; ++ky)
            for (int kx = 0; kx < k.kernel; ++kx)
              s += b16(w[((size_t(co) * k.in_channels + ci) * k.kernel + ky) * k.kernel + kx]) *
                   b16(in[ci * in_plane + size_t(r + ky * k.dilation) * in_row + x + kx * k.dilation]);
        float y = float(s + (k.bias ? bias[co] : 0.0f));
        if (k.leaky && !(y > 0)) y *= 0.2f;
        out[(size_t(co) * k.rows + r) * k.width + x] = y;
      }
  return out;
}

class Bf16Kernel : public ::testing::TestWithParam<KernelCase> {};

TEST_P(Bf16Kernel, MatchesScalarReferenceOnBf16Operands) {
  SKIP_WITHOUT_BF16();
  const KernelCase& k = GetParam();
  const int span = k.dilation * (k.kernel - 1) + 1;
  const int in_row = k.width + span - 1 + 3, in_rows = k.rows + span - 1;
  const size_t in_plane = size_t(in_row) * in_rows + 5;
  InitRng rng(17);
  std::vector<float> in(in_plane * k.in_channels), w(size_t(k.out_channels) * k.in_channels * k.kernel * k.kernel),
      bias(k.out_channels);
  for (float& v : in) v = 2 * rng.uniform() - 1;
  for (float& v : w) v = 2 * rng.uniform() - 1;
  for (float& v : bias) v = rng.uniform() - 0.5f;
  std::vector<uint32_t> pairs(kernel::channel_pairs(k.in_channels) * in_plane);
  kernel::pair_planes(in.data(), k.in_channels, in_plane, pairs.data());
  const std::vector<uint32_t> packed = kernel::pack_weights_bf16(w.data(), k.out_channels, k.in_channels, k.kernel * k.kernel);
  std::vector<int> taps;
  for (int ky = 0; ky < k.kernel; ++ky)
    for (int kx = 0; kx < k.kernel; ++kx) taps.push_back(ky * k.dilation * in_row + kx * k.dilation);

  const size_t out_plane = size_t(k.rows) * k.width;
  std::vector<uint32_t> out_pairs(kernel::channel_pairs(k.out_channels) * out_plane, 0xDEADBEEFu);
  std::vector<float> out_floats(k.out_channels * out_plane, -7.0f);
  kernel::DirectConvBf16 dc;
  dc.pairs = pairs.data();
  dc.in_plane = in_plane;
  dc.in_row = size_t(in_row);
  dc.in_channels = k.in_channels;
  dc.taps = taps.data();
  dc.tap_count = int(taps.size());
  dc.packed = packed.data();
  dc.out_channels = k.out_channels;
  if (k.pairs_out)
    dc.out_pairs = out_pairs.data();
  else
    dc.out_floats = out_floats.data();
  dc.out_plane = out_plane;
  dc.out_row = size_t(k.width);
  dc.width = k.width;
  dc.bias = k.bias ? bias.data() : nullptr;
  dc.leaky = k.leaky;
  dc.row_step = k.dilation;
  kernel::direct_conv_rows_bf16(dc, 0, k.rows);

  const std::vector<float> want = reference(k, in, in_plane, in_row, w, bias);
  std::vector<float> got(want.size());
  if (k.pairs_out) {
    kernel::unpair_planes(out_pairs.data(), k.out_channels, out_plane, got.data());
    if (k.out_channels % 2)  // the last pair's empty half is written as zero
      for (size_t i = 0; i < out_plane; ++i) EXPECT_EQ(out_pairs[(k.out_channels / 2) * out_plane + i] >> 16, 0u);
  } else {
    got = out_floats;
  }
  // fp32 accumulation against double: a few fp32 ulps of the sum's magnitude; a bf16 output
  // also one bf16 rounding step (2^-8 relative).
  const double terms = double(k.in_channels) * k.kernel * k.kernel;
  for (size_t i = 0; i < want.size(); ++i) {
    const double tol = 4e-7 * terms + (k.pairs_out ? std::abs(want[i]) / 128 : 0.0);
    ASSERT_NEAR(got[i], want[i], tol) << "output " << i;
  }
}

INSTANTIATE_TEST_SUITE_P(Shapes, Bf16Kernel,
                         ::testing::Values(KernelCase{8, 16, 1, 1, 1, 48, false, false, true},
                                           KernelCase{48, 200, 1, 1, 1, 100, false, false, true},  // layer 1
                                           KernelCase{48, 48, 1, 1, 1, 1000, true, true, true},
                                           KernelCase{3, 48, 1, 1, 1, 37, false, true, false},     // layer 13
                                           KernelCase{48, 48, 3, 1, 5, 50, true, true, true},
                                           KernelCase{48, 48, 3, 8, 3, 130, true, true, true},
                                           KernelCase{13, 7, 3, 2, 4, 17, true, true, true},       // odd counts
                                           KernelCase{13, 7, 3, 2, 4, 9, true, true, false},
                                           KernelCase{5, 3, 1, 1, 1, 1, true, true, false},
                                           KernelCase{48, 48, 3, 1, 2, 600, true, true, true}),  // prefetching rows
                         [](const ::testing::TestParamInfo<KernelCase>& info) { return case_name(info.param); });

TEST(Bf16Kernel, FloatInputIsConvertedAsThePairPlanes) {
  SKIP_WITHOUT_BF16();
  // Values that exercise the rounding: halfway cases, denormals, large and tiny magnitudes.
  const int cin = 9, cout = 16, width = 70;
  std::vector<float> in(size_t(cin) * width);
  InitRng rng(5);
  const float specials[] = {bits_to_float(0x3F808000u), bits_to_float(0x3F818000u), bits_to_float(0x00000001u),
                            bits_to_float(0x80400000u), 1e30f, -1e-30f, 0.0f, -0.0f};
  for (size_t i = 0; i < in.size(); ++i) in[i] = i % 5 == 0 ? specials[(i / 5) % 8] : 4 * rng.uniform() - 2;
  std::vector<float> w(size_t(cout) * cin);
  for (float& v : w) v = rng.uniform() - 0.5f;
  const std::vector<uint32_t> packed = kernel::pack_weights_bf16(w.data(), cout, cin, 1);
  std::vector<uint32_t> pairs(kernel::channel_pairs(cin) * size_t(width));
  kernel::pair_planes(in.data(), cin, width, pairs.data());
  const int tap = 0;
  auto run = [&](bool from_floats) {
    std::vector<uint32_t> out(kernel::channel_pairs(cout) * size_t(width));
    kernel::DirectConvBf16 dc;
    dc.floats = from_floats ? in.data() : nullptr;
    dc.pairs = from_floats ? nullptr : pairs.data();
    dc.in_plane = size_t(width);
    dc.in_channels = cin;
    dc.taps = &tap;
    dc.tap_count = 1;
    dc.packed = packed.data();
    dc.out_channels = cout;
    dc.out_pairs = out.data();
    dc.out_plane = size_t(width);
    dc.width = width;
    kernel::direct_conv_rows_bf16(dc, 0, 1);
    return out;
  };
  EXPECT_EQ(run(true), run(false));
}

// Relative RMS difference and the largest absolute one between two tensors of one shape.
struct Difference {
  double relative_rms, max_abs;
};
Difference difference(const Tensor& a, const Tensor& b) {
  double num = 0, den = 0, worst = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double d = double(a.data()[i]) - b.data()[i];
    num += d * d;
    den += double(b.data()[i]) * b.data()[i];
    worst = std::max(worst, std::abs(d));
  }
  return {std::sqrt(num / std::max(den, 1e-30)), worst};
}

DenoiseNetConfig small_net(int input_channels, Padding padding) {
  DenoiseNetConfig c;
  c.input_channels = input_channels;
  c.padding = padding;
  c.init = InitScheme::Xavier;
  c.seed = 3;
  return c;
}

TEST(Bf16DenoiseNet, CloseToFp32InferenceValidAndSame) {
  SKIP_WITHOUT_BF16();
  for (Padding padding : {Padding::Valid, Padding::Same}) {
    DenoiseNet net(small_net(37, padding));  // odd N: the first layer's last pair is half-empty
    const Tensor x = test::random_tensor(2, 37, 45, 71, 9);
    const Tensor want = net.infer(x);
    const Tensor got = Bf16DenoiseNet(net).infer(x);
    ASSERT_EQ(got.shape_string(), want.shape_string());
    const Difference d = difference(got, want);
    EXPECT_LT(d.relative_rms, 0.02) << padding_name(padding);
    EXPECT_GT(d.relative_rms, 0.0) << "bf16 rounding should move the output a little";
  }
}

// Winograd F(2,3) down the columns of the 3x3 layers (conv_kernel_bf16.h) moves the output from
// fp32 about as far as the direct bf16 kernel does, and by a different rounding. Heights that
// leave a row without its partner at every dilation, and widths of several chunks and a
// ragged last one, take every path.
TEST(Bf16DenoiseNet, WinogradColumnsAreAsCloseToFp32AsDirect) {
  SKIP_WITHOUT_BF16();
  for (Padding padding : {Padding::Valid, Padding::Same})
    for (const auto& [h, w] : {std::pair{45, 71}, std::pair{67, 300}}) {
      DenoiseNet net(small_net(21, padding));
      const Tensor x = test::random_tensor(2, 21, h, w, 5);
      const Tensor want = net.infer(x);
      const std::vector<int> fp32 = Bf16DenoiseNet::default_fp32_layers(net);
      const Tensor winograd = Bf16DenoiseNet(net, fp32, true).infer(x);
      const Tensor direct = Bf16DenoiseNet(net, fp32, false).infer(x);
      ASSERT_EQ(winograd.shape_string(), want.shape_string());
      const Difference dw = difference(winograd, want), dd = difference(direct, want), between = difference(winograd, direct);
      const std::string where = std::string(padding_name(padding)) + " " + std::to_string(h) + "x" + std::to_string(w);
      EXPECT_GT(between.max_abs, 0.0) << where << ": Winograd should round differently";
      EXPECT_LT(dw.relative_rms, 2.0 * dd.relative_rms + 1e-4) << where;
      EXPECT_LT(dw.relative_rms, 0.02) << where;
      // The same bits on one thread as on several.
      const int threads = nn_threads();
      set_nn_threads(1);
      const Tensor alone = Bf16DenoiseNet(net, fp32, true).infer(x);
      set_nn_threads(threads);
      EXPECT_EQ(difference(alone, winograd).max_abs, 0.0) << where;
    }
}

TEST(Bf16DenoiseNet, LatePlanesOfTemporalModels) {
  SKIP_WITHOUT_BF16();
  DenoiseNetConfig c = small_net(20, Padding::Valid);
  c.late_channels = 12;
  DenoiseNet net(c);
  const Tensor x = test::random_tensor(1, 20, 40, 40, 1), late = test::random_tensor(1, 12, 40, 40, 2);
  const Bf16DenoiseNet bf16(net);
  const Difference d = difference(bf16.infer(x, &late), net.infer(x, &late));
  EXPECT_LT(d.relative_rms, 0.02);
  // The late planes are read: other planes give another output.
  const Tensor other = test::random_tensor(1, 12, 40, 40, 3);
  EXPECT_GT(difference(bf16.infer(x, &other), bf16.infer(x, &late)).relative_rms, 1e-3);
  EXPECT_THROW(bf16.infer(x), std::invalid_argument);
  c.first_width = 47;  // odd: the late planes would not start on a pair plane
  EXPECT_FALSE(Bf16DenoiseNet::supports(c));
  EXPECT_EQ(resolve_precision(Precision::Auto, c), Precision::Fp32);
}

TEST(Bf16DenoiseNet, RejectsWrongInputs) {
  SKIP_WITHOUT_BF16();
  DenoiseNet net(small_net(10, Padding::Valid));
  const Bf16DenoiseNet bf16(net);
  EXPECT_THROW(bf16.infer(test::random_tensor(1, 11, 40, 40, 1)), std::invalid_argument);
  EXPECT_THROW(bf16.infer(test::random_tensor(1, 10, 20, 20, 1)), std::invalid_argument);  // < receptive field
  const Tensor late = test::random_tensor(1, 12, 40, 40, 2);
  EXPECT_THROW(bf16.infer(test::random_tensor(1, 10, 40, 40, 1), &late), std::invalid_argument);
}

TEST(Bf16DenoiseNet, NonFiniteInputStaysNonFiniteWhereItReaches) {
  SKIP_WITHOUT_BF16();
  DenoiseNet net(small_net(8, Padding::Valid));
  Tensor x = test::random_tensor(1, 8, 40, 40, 4);
  x.at(0, 2, 20, 20) = std::numeric_limits<float>::quiet_NaN();
  const Tensor fp32 = net.infer(x), bf16 = Bf16DenoiseNet(net).infer(x);
  for (size_t i = 0; i < fp32.size(); ++i) EXPECT_EQ(std::isnan(fp32.data()[i]), std::isnan(bf16.data()[i])) << i;
}

TEST(Bf16Precision, NamesAndFallBack) {
  EXPECT_EQ(parse_precision("bf16"), Precision::Bf16);
  EXPECT_EQ(parse_precision("fp32"), Precision::Fp32);
  EXPECT_EQ(parse_precision("auto"), Precision::Auto);
  EXPECT_THROW(parse_precision("fp16"), std::invalid_argument);
  const DenoiseNetConfig c = small_net(10, Padding::Valid);
  EXPECT_EQ(resolve_precision(Precision::Fp32, c), Precision::Fp32);
  // With the generic kernels forced (as SHADETRACE_SIMD=generic does) there is no bf16 path:
  // auto falls back to fp32 and an explicit bf16 request is refused with the reason.
  const kernel::Isa before = kernel::active_isa();
  kernel::set_isa(kernel::Isa::Generic);
  EXPECT_FALSE(kernel::bf16_available());
  EXPECT_EQ(resolve_precision(Precision::Auto, c), Precision::Fp32);
  EXPECT_THROW(resolve_precision(Precision::Bf16, c), std::invalid_argument);
  DenoiseNet net(c);
  EXPECT_THROW(Bf16DenoiseNet{net}, std::invalid_argument);
  kernel::set_isa(before);
  EXPECT_EQ(resolve_precision(Precision::Auto, c), kernel::bf16_available() ? Precision::Bf16 : Precision::Fp32);
}

}  // namespace
}  // namespace st
