// SPDX-License-Identifier: MIT
#include "nn/parallel.h"

#include <immintrin.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace st {

namespace {

// A job is a count plus a function; workers and the caller claim indices from one atomic
// counter. Between jobs a worker spins on the job generation for a while before it sleeps on
// the condition variable: a training step issues a stream of short jobs (several per layer), and
// waking a sleeping thread takes longer than many of them run (a 1x1 layer's, say).
class ThreadPool {
 public:
  ~ThreadPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_.store(true);
    }
    wake_.notify_all();
    for (auto& t : workers_) t.join();
  }

  void run(size_t count, const std::function<void(size_t)>& fn, int threads) {
    std::lock_guard<std::mutex> run_lock(run_mutex_);
    ensure_workers(threads - 1);
    const int helpers = std::min<int>(threads - 1, int(count) - 1);
    fn_ = &fn;
    count_ = count;
    next_.store(0);
    error_ = nullptr;
    active_.store(helpers);
    wanted_.store(helpers);
    generation_.fetch_add(1);  // publishes the job (seq_cst, see loop())
    if (sleepers_.load() > 0) {
      { std::lock_guard<std::mutex> lock(mutex_); }
      wake_.notify_all();
    }
    work();
    // The helpers are running (or about to run) the last tasks: wait briefly, without a syscall.
    for (unsigned spins = 0; active_.load(std::memory_order_acquire) != 0; ++spins) {
      if (spins < 4096)
        _mm_pause();
      else
        std::this_thread::yield();
    }
    fn_ = nullptr;
    if (error_) std::rethrow_exception(error_);
  }

 private:
  // How long an idle worker polls for the next job before it sleeps.
  static constexpr std::chrono::microseconds kSpin{1000};

  void ensure_workers(int n) {
    while (int(workers_.size()) < n) workers_.emplace_back([this] { loop(); });
  }

  void work() {
    for (;;) {
      size_t i = next_.fetch_add(1);
      if (i >= count_) return;
      try {
        (*fn_)(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!error_) error_ = std::current_exception();
        next_.store(count_);
      }
    }
  }

  // Waits until the generation differs from `seen` (or stop); returns false on stop.
  bool wait_for_job(uint64_t seen) {
    auto changed = [&] { return stop_.load() || generation_.load() != seen; };
    const auto deadline = std::chrono::steady_clock::now() + kSpin;
    for (unsigned spins = 1;; ++spins) {
      if (changed()) return !stop_.load();
      _mm_pause();
      if (spins % 512 == 0) {
        if (std::chrono::steady_clock::now() > deadline) break;
        std::this_thread::yield();  // lets a runnable thread in when the cores are oversubscribed
      }
    }
    // No lost wake-up: sleepers_ is raised before the predicate is checked under the mutex, and
    // run() bumps the generation before it reads sleepers_ (both sequentially consistent).
    std::unique_lock<std::mutex> lock(mutex_);
    sleepers_.fetch_add(1);
    wake_.wait(lock, changed);
    sleepers_.fetch_sub(1);
    return !stop_.load();
  }

  void loop() {
    uint64_t seen = 0;
    while (wait_for_job(seen)) {
      seen = generation_.load();
      // Only `helpers` workers join a job; the others go back to waiting.
      if (wanted_.fetch_sub(1) <= 0) continue;
      work();
      active_.fetch_sub(1, std::memory_order_release);
    }
  }

  std::mutex run_mutex_, mutex_;
  std::condition_variable wake_;
  std::vector<std::thread> workers_;
  const std::function<void(size_t)>* fn_ = nullptr;
  size_t count_ = 0;
  std::atomic<size_t> next_{0};
  std::atomic<int> active_{0}, wanted_{0}, sleepers_{0};
  std::atomic<uint64_t> generation_{0};
  std::atomic<bool> stop_{false};
  std::exception_ptr error_;
};

ThreadPool& pool() {
  static ThreadPool p;
  return p;
}

std::atomic<int> g_threads{0};
thread_local bool t_inside_parallel = false;

}  // namespace

void set_nn_threads(int threads) { g_threads.store(std::max(0, threads)); }

int nn_threads() {
  int t = g_threads.load();
  if (t > 0) return t;
  return std::max(1u, std::thread::hardware_concurrency());
}

void parallel_for(size_t count, const std::function<void(size_t)>& fn) {
  int threads = nn_threads();
  if (count == 0) return;
  if (threads <= 1 || count == 1 || t_inside_parallel) {
    for (size_t i = 0; i < count; ++i) fn(i);
    return;
  }
  auto wrapped = [&](size_t i) {
    bool was = t_inside_parallel;
    t_inside_parallel = true;
    try {
      fn(i);
    } catch (...) {
      t_inside_parallel = was;
      throw;
    }
    t_inside_parallel = was;
  };
  pool().run(count, wrapped, threads);
}

}  // namespace st
