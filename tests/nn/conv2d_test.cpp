// SPDX-License-Identifier: MIT
#include "nn/conv2d.h"

#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "nn/parallel.h"
#include "test_util.h"

namespace st {
namespace {

// Direct seven-loop convolution in double: the oracle for the GEMM implementation.
Tensor naive_conv(const Conv2dConfig& c, const Tensor& x, const Tensor& w, const Tensor* b, int ho, int wo, int pt,
                  int pl) {
  Tensor y(x.n(), c.out_channels, ho, wo);
  for (int n = 0; n < x.n(); ++n)
    for (int co = 0; co < c.out_channels; ++co)
      for (int oy = 0; oy < ho; ++oy)
        for (int ox = 0; ox < wo; ++ox) {
          double s = b ? b->data()[co] : 0.0;
          for (int ci = 0; ci < c.in_channels; ++ci)
            for (int ky = 0; ky < c.kernel; ++ky)
              for (int kx = 0; kx < c.kernel; ++kx) {
                int iy = oy * c.stride + ky * c.dilation - pt, ix = ox * c.stride + kx * c.dilation - pl;
                if (iy >= 0 && iy < x.h() && ix >= 0 && ix < x.w())
                  s += double(w.at(co, ci, ky, kx)) * x.at(n, ci, iy, ix);
              }
          if (c.leaky_relu && s < 0) s *= c.leaky_slope;
          y.at(n, co, oy, ox) = float(s);
        }
  return y;
}

struct ConvCase {
  int in, out, kernel, stride, dilation;
  Padding padding;
  bool bias, leaky;
  int n, h, w;
};

Conv2dConfig config_of(const ConvCase& k) {
  Conv2dConfig c;
  c.in_channels = k.in;
  c.out_channels = k.out;
  c.kernel = k.kernel;
  c.stride = k.stride;
  c.dilation = k.dilation;
  c.padding = k.padding;
  c.bias = k.bias;
  c.leaky_relu = k.leaky;
  return c;
}

const ConvCase kCases[] = {
    {5, 4, 1, 1, 1, Padding::Valid, true, false, 2, 7, 9},
    {5, 4, 1, 1, 1, Padding::Same, false, true, 1, 6, 5},
    {3, 4, 3, 1, 1, Padding::Valid, true, true, 2, 9, 11},
    {3, 4, 3, 1, 2, Padding::Valid, true, false, 1, 9, 12},
    {3, 2, 3, 1, 4, Padding::Same, true, true, 2, 7, 10},
    {3, 4, 3, 1, 8, Padding::Valid, true, true, 1, 19, 21},
    {2, 3, 3, 1, 8, Padding::Same, true, false, 1, 11, 13},
    {3, 4, 4, 2, 1, Padding::Valid, true, true, 2, 11, 12},
    {3, 4, 4, 1, 1, Padding::Valid, false, false, 1, 9, 8},
    {3, 2, 4, 2, 1, Padding::Same, true, false, 1, 9, 10},
    // The kernels' special paths: a 1x1 layer with more than 64 inputs gathers its tiles (and
    // 9 outputs leave a partial channel block); rows of 512+ pixels prefetch, with full tiles
    // and a 2-pixel tail; a 96-pixel row is exactly two full tiles.
    {100, 9, 1, 1, 1, Padding::Valid, true, true, 1, 5, 41},
    {4, 5, 3, 1, 2, Padding::Same, true, true, 1, 3, 530},
    {3, 4, 3, 1, 1, Padding::Valid, true, true, 1, 4, 98},
    // 16+ outputs: the channel-lane weight gradient of the 3x3 layers.
    {3, 17, 3, 1, 2, Padding::Same, true, true, 1, 9, 10},
};

class Conv2dTest : public ::testing::TestWithParam<ConvCase> {};

TEST_P(Conv2dTest, ForwardMatchesDirectConvolution) {
  const ConvCase k = GetParam();
  Conv2d conv(config_of(k), "c");
  test::randomize(conv.weight().value, 11, 0.5f);
  if (conv.bias()) test::randomize(conv.bias()->value, 12, 0.5f);
  Tensor x = test::random_tensor(k.n, k.in, k.h, k.w, 13);
  Tensor y = conv.forward(x, false);
  int n = k.n, c = k.in, h = k.h, w = k.w;
  conv.output_shape(n, c, h, w);
  ASSERT_EQ(y.c(), k.out);
  ASSERT_EQ(y.h(), h);
  ASSERT_EQ(y.w(), w);
  const int span = k.dilation * (k.kernel - 1) + 1;
  int pt = 0, pl = 0;
  if (k.padding == Padding::Same) {
    EXPECT_EQ(h, (k.h + k.stride - 1) / k.stride);
    pt = std::max((h - 1) * k.stride + span - k.h, 0) / 2;
    pl = std::max((w - 1) * k.stride + span - k.w, 0) / 2;
  } else {
    EXPECT_EQ(h, (k.h - span) / k.stride + 1);
  }
  Tensor ref = naive_conv(config_of(k), x, conv.weight().value, conv.bias() ? &conv.bias()->value : nullptr, h, w, pt, pl);
  for (size_t i = 0; i < y.size(); ++i) ASSERT_NEAR(y.data()[i], ref.data()[i], 1e-5) << "element " << i;
}

TEST_P(Conv2dTest, GradientsMatchFiniteDifferences) {
  const ConvCase k = GetParam();
  Conv2d conv(config_of(k), "c");
  test::randomize(conv.weight().value, 21, 0.5f);
  if (conv.bias()) test::randomize(conv.bias()->value, 22, 0.5f);
  // Without the activation the loss is linear in every value, so a large step is exact; with
  // leaky ReLU a small one keeps kinks rare (the remaining ones are detected and skipped).
  test::GradCheckOptions o;
  if (k.leaky) {
    o.eps = 1e-3;
    o.atol = 2e-3;
  }
  test::check_layer_gradients(conv, test::random_tensor(k.n, k.in, k.h, k.w, 23), 24, o);
}

INSTANTIATE_TEST_SUITE_P(Shapes, Conv2dTest, ::testing::ValuesIn(kCases));

TEST(Conv2d, LargeInputSameResultForOneAndTwoThreads) {
  // Big enough for several tasks per image, so the partial-sum reduction is exercised; the
  // shapes reach the pixel-lane and channel-lane weight gradients and the one-pass 1x1 backward.
  struct Shape {
    int in, out, kernel, dilation;
  };
  for (const Shape s : {Shape{6, 5, 3, 2}, Shape{20, 24, 3, 2}, Shape{24, 20, 1, 1}}) {
    SCOPED_TRACE(std::to_string(s.in) + "->" + std::to_string(s.out) + " k" + std::to_string(s.kernel));
    Conv2dConfig c;
    c.in_channels = s.in;
    c.out_channels = s.out;
    c.kernel = s.kernel;
    c.dilation = s.dilation;
    c.padding = Padding::Same;
    c.leaky_relu = true;
    Conv2d conv(c, "c");
    test::randomize(conv.weight().value, 31, 0.3f);
    Tensor x = test::random_tensor(2, s.in, 70, 67, 32);
    auto run = [&](int threads, Tensor& y, Tensor& gx, Tensor& gw, Tensor& gb) {
      set_nn_threads(threads);
      conv.weight().grad.zero();
      conv.bias()->grad.zero();
      y = conv.forward(x, true);
      gx = conv.backward(x, y, test::random_like(y, 33), true);
      gw = conv.weight().grad;
      gb = conv.bias()->grad;
    };
    Tensor y1, gx1, gw1, gb1, y2, gx2, gw2, gb2;
    run(1, y1, gx1, gw1, gb1);
    run(2, y2, gx2, gw2, gb2);
    set_nn_threads(0);
    EXPECT_EQ(0, std::memcmp(y1.data(), y2.data(), y1.size() * 4));
    EXPECT_EQ(0, std::memcmp(gx1.data(), gx2.data(), gx1.size() * 4));
    EXPECT_EQ(0, std::memcmp(gw1.data(), gw2.data(), gw1.size() * 4));
    EXPECT_EQ(0, std::memcmp(gb1.data(), gb2.data(), gb1.size() * 4));
  }
}

TEST(Conv2d, RejectsBadShapesWithClearMessages) {
  Conv2dConfig c;
  c.in_channels = 3;
  c.out_channels = 2;
  c.kernel = 3;
  c.dilation = 8;
  Conv2d conv(c, "c");
  EXPECT_THROW(conv.forward(Tensor(1, 3, 10, 30), false), std::invalid_argument);  // smaller than span 17
  EXPECT_THROW(conv.forward(Tensor(1, 4, 30, 30), false), std::invalid_argument);  // channel count
  c.kernel = 0;
  EXPECT_THROW(Conv2d(c, "bad"), std::invalid_argument);
  EXPECT_EQ(parse_padding("same"), Padding::Same);
  EXPECT_THROW(parse_padding("full"), std::invalid_argument);
}

}  // namespace
}  // namespace st
