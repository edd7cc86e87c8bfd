// SPDX-License-Identifier: MIT
#include "nn/batch_norm.h"

#include <gtest/gtest.h>

#include <cmath>

#include "test_util.h"

namespace st {
namespace {

TEST(BatchNorm2d, TrainingOutputHasZeroMeanUnitVariancePerChannel) {
  BatchNorm2d bn(3, "bn");
  Tensor x = test::random_tensor(4, 3, 5, 6, 1, -2, 5);
  Tensor y = bn.forward(x, true);
  for (int c = 0; c < 3; ++c) {
    double s = 0, sq = 0, count = 4 * 30;
    for (int n = 0; n < 4; ++n)
      for (int i = 0; i < 30; ++i) {
        s += y.plane(n, c)[i];
        sq += double(y.plane(n, c)[i]) * y.plane(n, c)[i];
      }
    EXPECT_NEAR(s / count, 0, 1e-5);
    EXPECT_NEAR(sq / count, 1, 1e-3);
  }
}

TEST(BatchNorm2d, InferenceUsesRunningStatistics) {
  BatchNorm2d bn(1, "bn", 1e-5f, 0.5f);
  Tensor x(2, 1, 1, 2);
  x.data()[0] = 1;
  x.data()[1] = 3;
  x.data()[2] = 1;
  x.data()[3] = 3;  // mean 2, var 1
  bn.forward(x, true);
  EXPECT_FLOAT_EQ(bn.running_mean().data()[0], 1.0f);   // 0.5*0 + 0.5*2
  EXPECT_FLOAT_EQ(bn.running_var().data()[0], 1.0f);    // 0.5*1 + 0.5*1
  Tensor y = bn.forward(x, false);
  EXPECT_NEAR(y.data()[1], (3 - 1) / std::sqrt(1 + 1e-5), 1e-5);
  ASSERT_EQ(bn.buffers().size(), 2u);
  EXPECT_EQ(bn.buffers()[0].first, "bn.running_mean");
}

TEST(BatchNorm2d, GradientsMatchFiniteDifferences) {
  BatchNorm2d bn(3, "bn");
  test::randomize(bn.parameters()[0]->value, 5, 1.0f);
  test::randomize(bn.parameters()[1]->value, 6, 1.0f);
  test::GradCheckOptions o;
  o.eps = 1e-3;
  o.detect_kinks = false;
  o.atol = 1e-3;
  test::check_layer_gradients(bn, test::random_tensor(3, 3, 3, 5, 7), 8, o);
}

}  // namespace
}  // namespace st
