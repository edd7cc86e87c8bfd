// SPDX-License-Identifier: MIT
#include "nn/tensor.h"

#include <gtest/gtest.h>

#include <cstdint>

namespace st {
namespace {

TEST(Tensor, NchwLayoutAlignmentAndZeroInit) {
  Tensor t(2, 3, 4, 5);
  EXPECT_EQ(t.size(), 120u);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(t.data()) % 64, 0u);
  for (size_t i = 0; i < t.size(); ++i) ASSERT_EQ(t.data()[i], 0.0f);
  t.at(1, 2, 3, 4) = 7;
  EXPECT_EQ(t.data()[((1 * 3 + 2) * 4 + 3) * 5 + 4], 7.0f);
  EXPECT_EQ(t.plane(1, 2), t.data() + (1 * 3 + 2) * 20);
  EXPECT_EQ(t.shape_string(), "(2, 3, 4, 5)");
}

TEST(Tensor, CopiesAreDeepAndMovesEmptyTheSource) {
  Tensor a(1, 1, 2, 2);
  a.fill(3);
  Tensor b = a;
  b.data()[0] = 1;
  EXPECT_EQ(a.data()[0], 3.0f);
  Tensor c = std::move(a);
  EXPECT_EQ(c.data()[0], 3.0f);
  EXPECT_TRUE(a.empty());
}

TEST(Tensor, UninitializedHasShapeAndAlignment) {
  Tensor t = Tensor::uninitialized(3, 2, 5, 7);
  EXPECT_EQ(t.size(), 210u);
  EXPECT_EQ(t.shape_string(), "(3, 2, 5, 7)");
  EXPECT_EQ(reinterpret_cast<uintptr_t>(t.data()) % 64, 0u);
  EXPECT_THROW(Tensor::uninitialized(1, 1, -1, 1), std::invalid_argument);
}

TEST(Tensor, ReshapeAndShapeChecks) {
  Tensor t(2, 3, 4, 5);
  t.reshape(1, 6, 20, 1);
  EXPECT_EQ(t.c(), 6);
  EXPECT_THROW(t.reshape(1, 1, 1, 1), std::invalid_argument);
  EXPECT_THROW(Tensor(1, -1, 1, 1), std::invalid_argument);
  EXPECT_THROW(check_same_shape(Tensor(1, 1, 1, 2), Tensor(1, 1, 2, 1), "x"), std::invalid_argument);
}

}  // namespace
}  // namespace st
