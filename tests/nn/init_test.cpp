// SPDX-License-Identifier: MIT
#include "nn/init.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "test_util.h"

namespace st {
namespace {

Conv2dConfig conv3(int in, int out, int dilation, Padding p) {
  Conv2dConfig c;
  c.in_channels = in;
  c.out_channels = out;
  c.kernel = 3;
  c.dilation = dilation;
  c.padding = p;
  return c;
}

TEST(Init, IdentityConvCopiesTheSharedChannels) {
  Conv2d conv(conv3(4, 3, 2, Padding::Valid), "c");
  identity_init(conv);
  Tensor x = test::random_tensor(1, 4, 9, 8, 1);
  Tensor y = conv.forward(x, false);
  ASSERT_EQ(y.h(), 5);
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 5; ++r)
      for (int q = 0; q < 4; ++q) EXPECT_EQ(y.at(0, c, r, q), x.at(0, c, r + 2, q + 2));
}

TEST(Init, PassthroughSelectsColourInputs) {
  Conv2dConfig c;
  c.in_channels = 6;
  c.out_channels = 5;
  c.bias = false;
  Conv2d conv(c, "f");
  const int colour[3] = {3, 4, 5};
  passthrough_init(conv, colour, 3);
  Tensor x = test::random_tensor(1, 6, 2, 3, 2);
  Tensor y = conv.forward(x, false);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(y.plane(0, 0)[i], x.plane(0, 3)[i]);
    EXPECT_EQ(y.plane(0, 2)[i], x.plane(0, 5)[i]);
    EXPECT_EQ(y.plane(0, 4)[i], 0.0f);
  }
  const int bad[1] = {6};
  EXPECT_THROW(passthrough_init(conv, bad, 1), std::invalid_argument);
}

TEST(Init, XavierIsSeededAndBoundedWithTheRightVariance) {
  Conv2d a(conv3(48, 48, 1, Padding::Same), "a"), b(conv3(48, 48, 1, Padding::Same), "b");
  InitRng r1(7), r2(7);
  xavier_uniform_init(a, r1);
  xavier_uniform_init(b, r2);
  const Tensor& w = a.weight().value;
  EXPECT_EQ(0, std::memcmp(w.data(), b.weight().value.data(), w.size() * 4));
  const double limit = std::sqrt(6.0 / (9 * 96));
  double sq = 0;
  for (size_t i = 0; i < w.size(); ++i) {
    ASSERT_LE(std::fabs(w.data()[i]), limit);
    sq += double(w.data()[i]) * w.data()[i];
  }
  EXPECT_NEAR(sq / w.size(), limit * limit / 3, 0.05 * limit * limit / 3);  // variance of U(-a, a)
}

}  // namespace
}  // namespace st
