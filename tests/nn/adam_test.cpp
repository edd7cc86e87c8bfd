// SPDX-License-Identifier: MIT
#include "nn/adam.h"

#include <gtest/gtest.h>

#include <cmath>

namespace st {
namespace {

TEST(Adam, MatchesHandComputedSteps) {
  Parameter p("w", 1, 1, 1, 2);
  p.value.data()[0] = 1.0f;
  p.value.data()[1] = -2.0f;
  AdamOptions o;
  o.learning_rate = 0.1;
  Adam adam({&p}, o);
  const double grads[3][2] = {{0.5, -4.0}, {0.25, 1.0}, {-1.0, 0.0}};
  // By hand (TensorFlow's form): m_t = 0.9 m + 0.1 g, v_t = 0.999 v + 0.001 g^2,
  // w -= 0.1 sqrt(1 - 0.999^t) / (1 - 0.9^t) * m_t / (sqrt(v_t) + 1e-8).
  // Step 1 for w0: m = 0.05, v = 0.00025, rate = 0.1 * 0.0316070 / 0.1 = 0.0316070,
  // update = 0.0316070 * 0.05 / 0.0158114 = 0.1 (Adam's first step is lr * sign(g)).
  const double expected[3][2] = {
      {1.0 - 0.1, -2.0 + 0.1},
      // step 2, w0: m = 0.045 + 0.025 = 0.07, v = 0.00024975 + 0.0000625 = 0.00031225,
      // rate = 0.1 * sqrt(0.001999) / 0.19 = 0.0235317; update = 0.0235317 * 0.07 / 0.0176706 = 0.0932179
      {0.9 - 0.0932179, 0.0},
      {0.0, 0.0},
  };
  double w[2] = {1.0, -2.0}, m[2] = {0, 0}, v[2] = {0, 0};
  for (int t = 1; t <= 3; ++t) {
    p.grad.data()[0] = float(grads[t - 1][0]);
    p.grad.data()[1] = float(grads[t - 1][1]);
    adam.step();
    const double rate = 0.1 * std::sqrt(1 - std::pow(0.999, t)) / (1 - std::pow(0.9, t));
    for (int i = 0; i < 2; ++i) {
      m[i] = 0.9 * m[i] + 0.1 * grads[t - 1][i];
      v[i] = 0.999 * v[i] + 0.001 * grads[t - 1][i] * grads[t - 1][i];
      w[i] -= rate * m[i] / (std::sqrt(v[i]) + 1e-8);
      EXPECT_NEAR(p.value.data()[i], w[i], 2e-6) << "step " << t << " weight " << i;
    }
    if (t == 1) {
      EXPECT_NEAR(p.value.data()[0], expected[0][0], 1e-6);
      EXPECT_NEAR(p.value.data()[1], expected[0][1], 1e-6);
    }
    if (t == 2) {
      EXPECT_NEAR(p.value.data()[0], expected[1][0], 1e-6);
    }
  }
  EXPECT_EQ(adam.step_count(), 3);
}

TEST(Adam, ScheduleHookSetsTheRatePerStep) {
  Parameter p("w", 1, 1, 1, 1);
  AdamOptions o;
  o.learning_rate = 1.0;
  o.schedule = [](int64_t step, double base) { return step == 1 ? base : 0.0; };
  Adam adam({&p}, o);
  p.grad.data()[0] = 1;
  EXPECT_DOUBLE_EQ(adam.current_learning_rate(), 1.0);
  adam.step();
  EXPECT_NEAR(p.value.data()[0], -1.0, 1e-6);
  EXPECT_DOUBLE_EQ(adam.current_learning_rate(), 0.0);
  adam.step();
  EXPECT_NEAR(p.value.data()[0], -1.0, 1e-6);  // rate 0: no move
  adam.zero_grad();
  EXPECT_EQ(p.grad.data()[0], 0.0f);
}

}  // namespace
}  // namespace st
