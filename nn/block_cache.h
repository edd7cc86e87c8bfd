// SPDX-License-Identifier: MIT
// Storage of large tensors: 2 MB-page blocks, and a bounded cache of freed ones.
//
// A full-image activation is 100+ MB. Fresh memory from the kernel costs a page fault per page
// and the kernel's zeroing of every page (a large share of a layer's time, the more so for a
// 1x1 layer, which does little arithmetic per byte), and 4 KB pages cost TLB misses on the
// conv kernels' 48-plane access pattern. Freed large blocks are therefore kept (up to a fixed
// total) and handed to the next allocation they fit.
// The trade: a process's first training step is slower (fresh 2 MB pages are slow to back the
// first time), every later step and inference faster than with the cache on 4 KB pages, and a
// step's peak resident memory higher (bench_nn_speed prints the step times and that peak).
#pragma once

#include <cstddef>

namespace st::memory {

/// Blocks of at least this many bytes go through the cache; smaller ones use aligned_alloc.
constexpr size_t kLargeBlock = size_t(1) << 20;

/// 64-byte aligned storage for `bytes` (> 0). Throws std::bad_alloc.
float* allocate(size_t bytes);
/// Releases storage from allocate() (null is ignored).
void release(float* p);
/// Bytes held by freed blocks waiting for reuse (for tests and benchmarks).
size_t cached_bytes();

}  // namespace st::memory
