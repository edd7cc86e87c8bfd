// bench_store_overlap: can a core compute while its trace-plane stores drain to memory?
//
// Issue 3 asks for a full-trace render at most 1.5x the time of one without trace. The
// trace planes are written with streaming stores (runtime/executor.cpp) in runs of 8 KiB
// per plane and chunk, as this benchmark does. If the stores overlapped the shader's
// arithmetic, a trace would cost max(compute, stores); if not, compute + stores. Here
// each thread runs the executor's pattern with the arithmetic replaced by a register-only
// FMA chain of --work steps per 16 lanes (no memory traffic at all), over the same
// 960x640 x --planes floats, and times: arithmetic only, stores only, and both
// interleaved at --sub floats (2048: a whole chunk per plane, as the executor; smaller:
// finer interleaving). "both / (compute + stores)" near 1 means no overlap.
//
//   bench_store_overlap [--threads 2] [--planes 94] [--work 8] [--sub 2048]
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace {

constexpr size_t kPixels = 960 * 640, kChunk = 2048;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
#if !defined(__AVX512F__)
  (void)argc, (void)argv, (void)median;
  std::printf("bench_store_overlap needs an AVX-512 build (streaming stores of 64 bytes)\n");
  return 0;
#else
  int threads = 2, work = 8;
  size_t planes = 94, sub = 2048;
  CLI::App app{"Overlap of arithmetic and streaming trace-plane stores"};
  app.add_option("--threads", threads)->check(CLI::Range(1, 64));
  app.add_option("--planes", planes, "trace planes (macro_kaleidoscope: 94)")->check(CLI::Range(1, 2000));
  app.add_option("--work", work, "dependent FMAs per 16 lanes")->check(CLI::Range(0, 1000));
  app.add_option("--sub", sub, "floats per store run, 16 .. 2048")->check(CLI::IsMember({16, 64, 256, 1024, 2048}));
  CLI11_PARSE(app, argc, argv);

  float* trace = static_cast<float*>(::operator new[](planes * kPixels * sizeof(float), std::align_val_t(64)));
  std::fill(trace, trace + planes * kPixels, 0.0f);  // touched once, as a reused Frame
  auto run = [&](bool compute, bool store) {
    std::vector<double> ms;
    for (int rep = 0; rep < 9; ++rep) {
      std::atomic<size_t> next{0};
      const auto t0 = std::chrono::steady_clock::now();
      std::vector<std::thread> pool;
      for (int t = 0; t < threads; ++t)
        pool.emplace_back([&] {
          alignas(64) float lanes[kChunk];
          for (size_t i = 0; i < kChunk; ++i) lanes[i] = float(i) * 1e-3f;
          for (size_t start; (start = next++ * kChunk) < kPixels;)
            for (size_t p = 0; p < planes; ++p)
              for (size_t s = 0; s < kChunk; s += sub) {
                if (compute)
                  for (size_t i = s; i < s + sub; i += 16) {
                    __m512 v = _mm512_load_ps(lanes + i);
                    for (int k = 0; k < work; ++k) v = _mm512_fmadd_ps(v, v, _mm512_set1_ps(0.25f));
                    _mm512_store_ps(lanes + i, v);
                  }
                if (store)
                  for (size_t i = s; i < s + sub; i += 16)
                    _mm512_stream_ps(trace + p * kPixels + start + i, _mm512_load_ps(lanes + i));
              }
          _mm_sfence();
        });
      for (std::thread& t : pool) t.join();
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    return median(ms);
  };
  const double compute = run(true, false), store = run(false, true), both = run(true, true);
  const double bytes = double(planes) * kPixels * sizeof(float);
  std::printf("%d threads, %zu planes of 960x640 floats (%.0f MB), %d FMAs per 16 lanes, store runs of %zu floats; "
              "median of 9 (ms)\n",
              threads, planes, bytes / 1e6, work, sub);
  std::printf("arithmetic only %8.2f\nstores only     %8.2f  (%.1f GB/s)\nboth            %8.2f\n", compute, store,
              bytes / store / 1e6, both);
  std::printf("both / (arithmetic + stores) = %.2f  (1: no overlap; both / max = %.2f)\n", both / (compute + store),
              both / std::max(compute, store));
  ::operator delete[](trace, std::align_val_t(64));
  return 0;
#endif
}
