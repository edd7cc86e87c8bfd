// SPDX-License-Identifier: MIT
// A small std::thread pool for the heavy layers (nn/ must not depend on TBB).
//
// Determinism rule used everywhere in nn/: work is cut into tasks whose boundaries depend only
// on the problem size, never on the thread count, and every task writes its own outputs (or its
// own partial sum, reduced afterwards in task order). So 1 and 2 threads give identical bits.
#pragma once

#include <cstddef>
#include <functional>

namespace st {

/// Threads used by nn kernels; 0 (the default) = std::thread::hardware_concurrency().
void set_nn_threads(int threads);
int nn_threads();

/// Runs fn(i) for i in [0, count) on the pool; returns when all are done. Tasks are claimed in
/// increasing order; fn must not call parallel_for itself (nested calls run inline).
void parallel_for(size_t count, const std::function<void(size_t)>& fn);

}  // namespace st
