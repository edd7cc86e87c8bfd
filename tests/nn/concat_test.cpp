// SPDX-License-Identifier: MIT
#include "nn/concat.h"

#include <gtest/gtest.h>

#include <cstring>

#include "test_util.h"

namespace st {
namespace {

TEST(Concat, ConcatThenSplitRoundTrips) {
  Tensor a = test::random_tensor(2, 3, 4, 5, 1), b = test::random_tensor(2, 2, 4, 5, 2);
  Tensor ab = concat_channels({&a, &b});
  ASSERT_EQ(ab.c(), 5);
  EXPECT_EQ(ab.at(1, 3, 2, 1), b.at(1, 0, 2, 1));
  EXPECT_EQ(ab.at(1, 2, 3, 4), a.at(1, 2, 3, 4));
  auto parts = split_channels(ab, {3, 2});
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(0, std::memcmp(parts[0].data(), a.data(), a.size() * 4));
  EXPECT_EQ(0, std::memcmp(parts[1].data(), b.data(), b.size() * 4));
}

TEST(Concat, MismatchedShapesAreRejected) {
  Tensor a(1, 2, 4, 4), b(1, 2, 4, 5);
  EXPECT_THROW(concat_channels({&a, &b}), std::invalid_argument);
  EXPECT_THROW(split_channels(a, {1, 2}), std::invalid_argument);
}

TEST(Concat, CenterCropTakesTheMiddle) {
  Tensor x = test::random_tensor(1, 2, 7, 9, 3);
  Tensor y = center_crop(x, 3, 5);
  EXPECT_EQ(y.at(0, 1, 0, 0), x.at(0, 1, 2, 2));
  EXPECT_EQ(y.at(0, 1, 2, 4), x.at(0, 1, 4, 6));
  EXPECT_THROW(center_crop(x, 8, 2), std::invalid_argument);
}

}  // namespace
}  // namespace st
