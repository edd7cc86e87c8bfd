// SPDX-License-Identifier: MIT
// Storage of large tensors: 2 MB-page blocks, and a bounded cache of freed ones.
//
// A full-image activation is 100+ MB. Fresh memory from the kernel costs a page fault per page
// and the kernel's zeroing of every page (a fifth of a 3x3 layer's time, more for a 1x1 layer),
// and 4 KB pages cost TLB misses on the conv kernels' 48-plane access pattern. Freed large
// blocks are therefore kept (up to a fixed total) and handed to the next allocation they fit.
// Measured cost on this VM: a process's first training step (1x200x352x352) is ~1.5 s slower
// (fresh 2 MB pages are slow to back the first time), every later step and inference 3-8%
// faster than with the cache on 4 KB pages; peak RSS of that step 504 -> ~640 MiB.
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
