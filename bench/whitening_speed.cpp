// Speed of trace whitening. Targets: statistics over 100 tiles of 128x128 x 200 channels
// in < 5 s (streaming accumulator, bounded memory); applying to a 960x640 x 200 frame in
// < 0.2 s. Prints medians (3 runs of the statistics, 7 of the apply).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "runtime/whitening.h"

namespace {

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main() {
  constexpr size_t kChannels = 200, kTile = 128 * 128, kTiles = 100;
  // A pool of 8 distinct tiles (generating 100 random tiles would dominate the run); each
  // is fed with a different offset so the accumulator sees 100 different tiles.
  std::mt19937 rng(1);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::vector<std::vector<float>> pool(8, std::vector<float>(kChannels * kTile));
  for (auto& tile : pool)
    for (size_t c = 0; c < kChannels; ++c)
      for (size_t i = 0; i < kTile; ++i) {
        float v = normal(rng) * static_cast<float>(1 + c);
        if (c % 10 == 0) v = std::floor(v);               // some discrete-ish channels
        if (i % 997 == 0) v = c % 2 ? INFINITY : NAN;     // specials
        if (i % 4999 == 0) v = 1e30f;
        tile[c * kTile + i] = v;
      }

  std::vector<double> stats_times;
  for (int run = 0; run < 3; ++run) {
    const auto start = std::chrono::steady_clock::now();
    st::WhiteningAccumulator acc(kChannels);
    for (size_t t = 0; t < kTiles; ++t) {
      const std::vector<float>& tile = pool[t % pool.size()];
      std::vector<const float*> planes(kChannels);
      const size_t shift = (t * 131) % 1024;  // a different window of the pool tile
      for (size_t c = 0; c < kChannels; ++c) planes[c] = tile.data() + c * kTile + shift;
      acc.add(planes, kTile - 1024);
    }
    const st::WhiteningStats s = acc.finish();
    stats_times.push_back(seconds_since(start));
    if (run == 0) std::printf("statistics: %zu channels, %zu values per channel\n", s.size(), acc.values_per_channel());
  }
  std::printf("statistics over %zu tiles of 128x128 x %zu channels: median %.3f s of 3  [target < 5 s]\n", kTiles,
              kChannels, median(stats_times));

  constexpr size_t kPixels = 960 * 640;
  std::vector<float> frame(kChannels * kPixels), original(kChannels * kPixels);
  for (size_t i = 0; i < original.size(); ++i) original[i] = pool[0][i % pool[0].size()];
  std::vector<const float*> in(kChannels);
  for (size_t c = 0; c < kChannels; ++c) in[c] = original.data() + c * kPixels;
  const st::WhiteningStats stats = st::compute_whitening(in, kPixels);
  std::vector<float*> planes(kChannels);
  for (size_t c = 0; c < kChannels; ++c) planes[c] = frame.data() + c * kPixels;
  std::vector<double> apply_times;
  for (int run = 0; run < 7; ++run) {
    std::copy(original.begin(), original.end(), frame.begin());  // fresh input, not timed
    const auto start = std::chrono::steady_clock::now();
    st::whiten_planes(stats, planes, kPixels);
    apply_times.push_back(seconds_since(start));
  }
  std::printf("apply to 960x640 x %zu channels: median %.3f s of 7  [target < 0.2 s]\n", kChannels, median(apply_times));
  // The floor for an in-place pass over the same 491 MB: a trivial scale with the same
  // threading. Whitening close to it means the apply is memory-bound, not compute-bound.
  std::vector<double> floor_times;
  for (int run = 0; run < 7; ++run) {
    const auto start = std::chrono::steady_clock::now();
    tbb::parallel_for(size_t{0}, frame.size() / 16384, [&](size_t b) {
      float* q = frame.data() + b * 16384;
      for (size_t i = 0; i < 16384; ++i) q[i] *= 1.0001f;
    });
    floor_times.push_back(seconds_since(start));
  }
  std::printf("memory floor (in-place x*1.0001 over the same planes): median %.3f s of 7\n", median(floor_times));
  std::printf("threads available: %d\n", tbb::this_task_arena::max_concurrency());
  return 0;
}
