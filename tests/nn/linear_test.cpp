// SPDX-License-Identifier: MIT
#include "nn/linear.h"

#include <gtest/gtest.h>

#include "test_util.h"

namespace st {
namespace {

TEST(Linear, ForwardIsMatrixVectorProductPlusBias) {
  Linear fc(3, 2, true, false, "fc");
  // W = [[1 2 3] [4 5 6]], b = [0.5, -1]
  for (int i = 0; i < 6; ++i) fc.weight().value.data()[i] = float(i + 1);
  fc.bias()->value.data()[0] = 0.5f;
  fc.bias()->value.data()[1] = -1;
  Tensor x(1, 3, 1, 1);
  x.data()[0] = 1;
  x.data()[1] = 0;
  x.data()[2] = -1;
  Tensor y = fc.forward(x, false);
  ASSERT_EQ(y.c(), 2);
  EXPECT_FLOAT_EQ(y.data()[0], 1 - 3 + 0.5f);
  EXPECT_FLOAT_EQ(y.data()[1], 4 - 6 - 1.0f);
}

TEST(Linear, FlattensItsInputAndChecksTheSize) {
  Linear fc(12, 5, true, false, "fc");
  EXPECT_EQ(fc.forward(Tensor(2, 3, 1, 4), false).c(), 5);
  EXPECT_THROW(fc.forward(Tensor(2, 3, 1, 5), false), std::invalid_argument);
}

TEST(Linear, GradientsMatchFiniteDifferences) {
  Linear fc(7, 5, true, false, "fc");
  test::randomize(fc.weight().value, 1, 0.5f);
  test::randomize(fc.bias()->value, 2, 0.5f);
  test::check_layer_gradients(fc, test::random_tensor(3, 7, 1, 1, 3), 4);
}

TEST(Linear, LeakyGradientsMatchFiniteDifferences) {
  Linear fc(6, 4, true, true, "fc");
  test::randomize(fc.weight().value, 5, 0.5f);
  test::GradCheckOptions o;
  o.eps = 1e-3;
  o.atol = 1e-3;
  test::check_layer_gradients(fc, test::random_tensor(4, 3, 1, 2, 6), 7, o);
}

TEST(Conv1d, GradientsMatchFiniteDifferencesOverSequences) {
  auto conv = make_conv1d(5, 3, true, false, "c1");
  test::randomize(conv->weight().value, 8, 0.5f);
  Tensor x = test::random_tensor(2, 5, 1, 40, 9);
  EXPECT_EQ(conv->forward(x, false).w(), 40);
  test::check_layer_gradients(*conv, x, 10);
}

}  // namespace
}  // namespace st
