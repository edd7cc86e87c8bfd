// SPDX-License-Identifier: MIT
#include "nn/parallel.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace st {

namespace {

// Workers sleep on a condition variable between jobs; a job is a count plus a function, and
// workers and the caller claim indices from one atomic counter.
class ThreadPool {
 public:
  ~ThreadPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& t : workers_) t.join();
  }

  void run(size_t count, const std::function<void(size_t)>& fn, int threads) {
    std::lock_guard<std::mutex> run_lock(run_mutex_);
    ensure_workers(threads - 1);
    int helpers = std::min<int>(threads - 1, int(count) - 1);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      fn_ = &fn;
      count_ = count;
      next_.store(0);
      active_ = helpers;
      wanted_ = helpers;
      error_ = nullptr;
      ++generation_;
    }
    wake_.notify_all();
    work();
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [&] { return active_ == 0; });
    fn_ = nullptr;
    if (error_) std::rethrow_exception(error_);
  }

 private:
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

  void loop() {
    uint64_t seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || (generation_ != seen && wanted_ > 0); });
        if (stop_) return;
        seen = generation_;
        --wanted_;
      }
      work();
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (--active_ == 0) done_.notify_all();
      }
    }
  }

  std::mutex run_mutex_, mutex_;
  std::condition_variable wake_, done_;
  std::vector<std::thread> workers_;
  const std::function<void(size_t)>* fn_ = nullptr;
  size_t count_ = 0;
  std::atomic<size_t> next_{0};
  int active_ = 0, wanted_ = 0;
  uint64_t generation_ = 0;
  bool stop_ = false;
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
