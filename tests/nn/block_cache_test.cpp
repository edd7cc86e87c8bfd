// SPDX-License-Identifier: MIT
#include "nn/block_cache.h"

#include <gtest/gtest.h>

#include <cstdint>

#include "nn/tensor.h"

namespace st {
namespace {

TEST(BlockCache, FreedLargeBlocksAreReusedAndAligned) {
  const size_t bytes = memory::kLargeBlock * 3;
  float* a = memory::allocate(bytes);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(a) % 64, 0u);
  a[bytes / sizeof(float) - 1] = 1.0f;  // the whole size is usable
  const size_t before = memory::cached_bytes();
  memory::release(a);
  EXPECT_GE(memory::cached_bytes(), before + bytes);
  float* b = memory::allocate(bytes);  // best fit: the block just freed
  EXPECT_EQ(b, a);
  EXPECT_EQ(memory::cached_bytes(), before);
  memory::release(b);
}

TEST(BlockCache, MuchLargerBlocksAreNotHandedToSmallRequests) {
  float* big = memory::allocate(memory::kLargeBlock * 8);
  memory::release(big);
  float* small = memory::allocate(memory::kLargeBlock * 2);
  EXPECT_NE(small, big);  // would pin 4x the memory asked for
  memory::release(small);
}

TEST(BlockCache, ZeroedTensorsStayZeroOnReusedMemory) {
  const int planes = int(memory::kLargeBlock / (64 * 64 * sizeof(float))) + 1;
  {
    Tensor dirty(1, planes, 64, 64);
    dirty.fill(5.0f);
  }
  Tensor t(1, planes, 64, 64);  // likely the block `dirty` left; must still read as zeros
  for (size_t i = 0; i < t.size(); ++i) ASSERT_EQ(t.data()[i], 0.0f);
}

}  // namespace
}  // namespace st
