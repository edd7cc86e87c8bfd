// SPDX-License-Identifier: MIT
#include "nn/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

namespace st {
namespace {

TEST(ParallelFor, RunsEveryIndexExactlyOnce) {
  for (int threads : {1, 2, 3}) {
    set_nn_threads(threads);
    std::vector<std::atomic<int>> hits(1000);
    parallel_for(hits.size(), [&](size_t i) { hits[i]++; });
    for (auto& h : hits) EXPECT_EQ(h.load(), 1);
  }
  set_nn_threads(0);
  EXPECT_GE(nn_threads(), 1);
}

TEST(ParallelFor, NestedCallsRunInline) {
  set_nn_threads(2);
  std::atomic<int> total{0};
  parallel_for(4, [&](size_t) { parallel_for(5, [&](size_t) { total++; }); });
  EXPECT_EQ(total.load(), 20);
  set_nn_threads(0);
}

TEST(ParallelFor, PropagatesExceptions) {
  set_nn_threads(2);
  EXPECT_THROW(parallel_for(10, [](size_t i) { if (i == 7) throw std::runtime_error("x"); }), std::runtime_error);
  std::atomic<int> after{0};
  parallel_for(3, [&](size_t) { after++; });  // the pool still works
  EXPECT_EQ(after.load(), 3);
  set_nn_threads(0);
}

// Many short jobs back to back, with fewer tasks than workers and sleeps between some jobs:
// exercises the spinning hand-over (workers that find no free slot, workers that fell asleep).
TEST(ParallelFor, ManyShortJobsWithIdleWorkers) {
  for (int threads : {2, 4}) {
    set_nn_threads(threads);
    for (int job = 0; job < 2000; ++job) {
      const size_t count = 1 + job % 3;
      std::vector<std::atomic<int>> hits(count);
      parallel_for(count, [&](size_t i) { hits[i]++; });
      for (auto& h : hits) ASSERT_EQ(h.load(), 1);
      if (job % 500 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(3));  // past the spin
    }
  }
  set_nn_threads(0);
}

}  // namespace
}  // namespace st
