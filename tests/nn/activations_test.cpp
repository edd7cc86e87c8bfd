// SPDX-License-Identifier: MIT
#include "nn/activations.h"

#include <gtest/gtest.h>

#include <cmath>

#include "test_util.h"

namespace st {
namespace {

// Inputs kept away from 0 so the kink of leaky ReLU is never inside a finite-difference step.
Tensor away_from_zero(int n, int c, int h, int w, uint64_t seed) {
  Tensor t = test::random_tensor(n, c, h, w, seed);
  for (size_t i = 0; i < t.size(); ++i) t.data()[i] += t.data()[i] >= 0 ? 0.1f : -0.1f;
  return t;
}

TEST(LeakyRelu, ForwardValues) {
  LeakyRelu act(0.2f);
  Tensor x(1, 1, 1, 4);
  x.data()[0] = -2;
  x.data()[1] = 0;
  x.data()[2] = 3;
  x.data()[3] = -0.5f;
  Tensor y = act.forward(x, false);
  EXPECT_FLOAT_EQ(y.data()[0], -0.4f);
  EXPECT_FLOAT_EQ(y.data()[1], 0.0f);
  EXPECT_FLOAT_EQ(y.data()[2], 3.0f);
  EXPECT_FLOAT_EQ(y.data()[3], -0.1f);
}

TEST(LeakyRelu, GradientsMatchFiniteDifferences) {
  LeakyRelu act(0.2f);
  test::check_layer_gradients(act, away_from_zero(2, 3, 5, 7, 1), 2);
}

TEST(Sigmoid, ValuesAreStableForLargeInputs) {
  EXPECT_FLOAT_EQ(sigmoid(0), 0.5f);
  EXPECT_FLOAT_EQ(sigmoid(100), 1.0f);
  EXPECT_NEAR(sigmoid(-100), 0.0f, 1e-30);
  EXPECT_FALSE(std::isnan(sigmoid(-1000)));
  EXPECT_NEAR(sigmoid(2), 1 / (1 + std::exp(-2.0)), 1e-7);
}

TEST(Sigmoid, GradientsMatchFiniteDifferences) {
  Sigmoid s;
  test::GradCheckOptions o;
  o.eps = 1e-3;
  o.detect_kinks = false;
  test::check_layer_gradients(s, test::random_tensor(1, 3, 5, 3, 3, -4, 4), 4, o);
}

}  // namespace
}  // namespace st
