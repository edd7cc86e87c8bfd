// SPDX-License-Identifier: MIT
#include "nn/block_cache.h"

#include <sys/mman.h>

#include <cstdlib>
#include <iterator>
#include <map>
#include <mutex>
#include <new>
#include <unordered_map>

namespace st::memory {

namespace {

constexpr size_t kAlignment = 64;
constexpr size_t kHugePage = size_t(2) << 20;
// Freed blocks kept for reuse, in total. Bounds the extra resident memory the cache can cause.
constexpr size_t kCacheLimit = size_t(1) << 30;

struct Cache {
  std::mutex mutex;
  std::unordered_map<float*, size_t> live;  // large blocks handed out, by their rounded size
  std::multimap<size_t, float*> free;       // freed large blocks by size
  size_t free_bytes = 0;
};

Cache& cache() {
  static Cache* c = new Cache;  // never destroyed: tensors may be freed during static destruction
  return *c;
}

}  // namespace

float* allocate(size_t bytes) {
  if (bytes < kLargeBlock) {
    void* p = std::aligned_alloc(kAlignment, (bytes + kAlignment - 1) / kAlignment * kAlignment);
    if (!p) throw std::bad_alloc();
    return static_cast<float*>(p);
  }
  const size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
  Cache& c = cache();
  {
    std::lock_guard<std::mutex> lock(c.mutex);
    // Best fit, but never a block much larger than asked for (it would pin unused memory).
    auto it = c.free.lower_bound(rounded);
    if (it != c.free.end() && it->first <= rounded + rounded / 4) {
      float* p = it->second;
      c.live.emplace(p, it->first);
      c.free_bytes -= it->first;
      c.free.erase(it);
      return p;
    }
  }
  void* p = std::aligned_alloc(kHugePage, rounded);
  if (!p) throw std::bad_alloc();
  madvise(p, rounded, MADV_HUGEPAGE);  // advice only: failure is harmless
  std::lock_guard<std::mutex> lock(c.mutex);
  c.live.emplace(static_cast<float*>(p), rounded);
  return static_cast<float*>(p);
}

void release(float* p) {
  if (!p) return;
  Cache& c = cache();
  std::unique_lock<std::mutex> lock(c.mutex);
  auto it = c.live.find(p);
  if (it == c.live.end()) {
    lock.unlock();
    std::free(p);
    return;
  }
  const size_t size = it->second;
  c.live.erase(it);
  c.free.emplace(size, p);
  c.free_bytes += size;
  // Over the limit: return the largest blocks to the system first, they pin the most memory.
  while (c.free_bytes > kCacheLimit) {
    auto last = std::prev(c.free.end());
    c.free_bytes -= last->first;
    std::free(last->second);
    c.free.erase(last);
  }
}

size_t cached_bytes() {
  Cache& c = cache();
  std::lock_guard<std::mutex> lock(c.mutex);
  return c.free_bytes;
}

}  // namespace st::memory
