// bench_render_vs_llvmpipe: per conformance shader at 960x640, 1 spp, the render time of
// Mesa llvmpipe (mesa_render, LP_NUM_THREADS = --threads), of shadec's Renderer without a
// trace, and of shadec's Renderer keeping the full trace (trace passes with strategy
// "full": every channel that survives the reductions, no subsampling) in memory. Medians
// of --runs renders each, after one warm-up render; file writing is excluded everywhere.
// Issue 3's targets: shadec without trace <= 1.0x llvmpipe, with full trace <= 1.5x
// shadec without trace.
//
// Also: the 1-thread time without trace and the 1 -> N thread scaling (target >= 1.8).
//
// This host's speed drifts over seconds (neighbouring VMs share its caches and
// memory), so each shader is measured in --rounds rounds of (llvmpipe, shadec, shadec 1T,
// shadec + trace), --runs renders each: times are medians over all rounds, ratios the
// medians of the per-round ratios (both sides of a ratio measured seconds apart).
//
// The trace planes are written at memory bandwidth, and a core may not compute while its
// streaming stores drain (bench_store_overlap measures whether it does at the executor's
// 8 KiB runs): "store bound" is
// 1 + (trace bytes / measured write bandwidth) / shadec time, what trace/none would be if
// the planes were written at the full streaming-store bandwidth and nothing else were
// added. "n bound" is the same for the subsampled trace of n channels that training and
// inference use: where it exceeds 1.5, issue 18's target for that trace lies below what the
// planes cost to write at all.
// Run from the repository root:  build/bench/bench_render_vs_llvmpipe [--runs 5] [--rounds 3] [--fresh-frames]
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "apps/lib/load_shader.h"
#include "compiler/passes/pipeline.h"
#include "runtime/render.h"
#include "tests/tools/conformance_suite.h"
#include "tests/tools/mesa_oracle.h"

namespace {

namespace fs = std::filesystem;

constexpr int kWidth = 960, kHeight = 640;
// Trace planes of one full-trace render pass are kept under this many bytes; a longer
// trace is rendered in bands of rows (each band's trace in memory, timed together).
constexpr size_t kTraceBytesPerPass = size_t(3) << 30;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

// Milliseconds to render the whole 960x640 frame, in bands of at most `band_rows` rows
// (equal heights, so one Frame of that size is reused by every band and every run, as a
// loop that renders tile after tile would: Renderer::render_into; --fresh-frames times
// Renderer::render, a newly allocated Frame per band).
bool g_fresh_frames = false;
double g_cpu_ms = 0;  // process CPU time of the last median_render_ms's median run

double process_cpu_ms() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return 1e3 * double(t.tv_sec) + 1e-6 * double(t.tv_nsec);
}

double time_render(const st::Renderer& renderer, st::RenderRequest request, int band_rows, st::Frame& frame) {
  const int bands = (kHeight + band_rows - 1) / band_rows;
  const int rows = (kHeight + bands - 1) / bands;
  auto t0 = std::chrono::steady_clock::now();
  for (int y = 0; y < kHeight; y += rows) {
    request.y0 = y;
    request.height = std::min(rows, kHeight - y);
    if (g_fresh_frames) frame = renderer.render(request);
    else renderer.render_into(request, frame);
    if (frame.color.empty()) std::fprintf(stderr, "empty frame\n");  // keeps the work observable
  }
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// A full 960x640 frame at 1 spp, colour only.
st::RenderRequest colour_only_request(float time, int threads, size_t chunk, float sigma) {
  st::RenderRequest request;
  request.sigma = sigma;
  request.image_width = request.width = kWidth;
  request.image_height = request.height = kHeight;
  request.time = time;
  request.threads = threads;
  request.chunk = chunk;
  request.jitter_channels = false;
  request.trace = false;
  return request;
}

double median_render_ms(const st::Renderer& renderer, const st::RenderRequest& request, int band_rows,
                        int runs) {
  st::Frame frame;
  time_render(renderer, request, band_rows, frame);  // warm-up: first-touch of buffers, executor setup
  std::vector<double> ms, cpu;
  for (int i = 0; i < runs; ++i) {
    const double c0 = process_cpu_ms();
    ms.push_back(time_render(renderer, request, band_rows, frame));
    cpu.push_back(process_cpu_ms() - c0);
  }
  g_cpu_ms = median(cpu);
  return median(ms);
}

// GB/s of streaming (non-temporal) stores from `threads` threads into a buffer of `bytes`
// that was touched before, in 8 KiB runs as the executor writes trace planes; median of 7.
double write_bandwidth_gbs(int threads, size_t bytes) {
  std::vector<float> storage(bytes / sizeof(float) + 16, 0.0f);
  float* const buffer = storage.data() + (64 - reinterpret_cast<uintptr_t>(storage.data()) % 64) % 64 / sizeof(float);
  constexpr size_t kRun = 2048;  // floats
  const size_t runs = bytes / sizeof(float) / kRun;
  tbb::task_arena arena(threads);
  std::vector<double> gbs;
  for (int r = 0; r < 7; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<size_t>(0, runs, 16), [&](const tbb::blocked_range<size_t>& range) {
        for (size_t k = range.begin(); k != range.end(); ++k) {
          float* dst = buffer + k * kRun;
#if defined(__AVX512F__)
          const __m512 v = _mm512_set1_ps(float(r));
          for (size_t i = 0; i < kRun; i += 16) _mm512_stream_ps(dst + i, v);
#else
          std::fill(dst, dst + kRun, float(r));
#endif
        }
#if defined(__AVX512F__)
        _mm_sfence();
#endif
      });
    });
    gbs.push_back(double(runs * kRun * sizeof(float)) /
                  std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count());
  }
  return median(gbs);
}

std::string default_mesa_render() {
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return (exe.parent_path().parent_path() / "tests" / "tools" / "mesa_render").string();
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 5, rounds = 3, threads = 2;
  float time = 1.7f, sigma = 0.3f;
  std::string shader_dir = "shaders/conformance";
  std::string mesa_render = default_mesa_render();
  CLI::App app{"Render time per conformance shader: Mesa llvmpipe vs shadec (no trace, full trace)"};
  app.add_option("--runs", runs, "timed renders per configuration and round (median)")->check(CLI::Range(1, 100));
  app.add_option("--rounds", rounds, "rounds of all configurations per shader (medians over rounds)")
      ->check(CLI::Range(1, 50));
  app.add_option("--threads", threads, "threads for llvmpipe (LP_NUM_THREADS) and shadec")->check(CLI::Range(1, 256));
  app.add_option("--time", time, "iTime");
  app.add_option("--sigma", sigma,
                 "shadec's sample jitter in pixels (0: pixel centres, as llvmpipe renders, and no random draws)");
  app.add_option("--shaders", shader_dir, "folder of .glsl shaders");
  app.add_option("--mesa-render", mesa_render, "path of the mesa_render binary");
  bool plain_only = false;
  size_t chunk = 0;
  app.add_option("--chunk", chunk, "executor samples per work item (0: the executor's default)");
  size_t versus_chunk = 0;
  app.add_option("--versus-chunk", versus_chunk,
                 "with --plain-only: also time this chunk size in every round, and print its time over --chunk's "
                 "(the median of per-round ratios: an A/B on a host whose speed drifts)");
  app.add_flag("--plain-only", plain_only,
               "only shadec without trace (threads and 1 thread), wall and process-CPU ms: for A/B runs on a "
               "loaded machine");
  app.add_flag("--fresh-frames", g_fresh_frames, "time Renderer::render (a new Frame per band) instead of render_into");
  CLI11_PARSE(app, argc, argv);
  const size_t shown_chunk = chunk > 0 ? chunk : st::ExecutorOptions{}.chunk;  // for the ratio's label

  std::vector<std::string> shaders;
  if (fs::is_directory(shader_dir))
    for (const auto& e : fs::directory_iterator(shader_dir))
      if (e.path().extension() == ".glsl") shaders.push_back(e.path().string());
  std::sort(shaders.begin(), shaders.end());
  if (shaders.empty()) {
    std::fprintf(stderr, "bench_render_vs_llvmpipe: no .glsl files in '%s' (run from the repository root)\n",
                 shader_dir.c_str());
    return 1;
  }

  const double bandwidth = plain_only ? 0.0 : write_bandwidth_gbs(threads, size_t(512) << 20);
  std::printf("960x640, 1 spp (shadec jitter sigma %.2f px), %d threads, median of %d renders x %d rounds (ms); "
              "llvmpipe: GALLIUM_DRIVER=llvmpipe LP_NUM_THREADS=%d\n",
              sigma, threads, runs, rounds, threads);
  std::printf("frames: %s; scaling: shadec without trace, 1 thread / %d threads\n",
              g_fresh_frames ? "a new Frame per render (Renderer::render)" : "one Frame reused (Renderer::render_into)",
              threads);
  if (!plain_only) {
    std::printf("streaming-store write bandwidth, %d threads: %.1f GB/s (for the store bound)\n", threads, bandwidth);
    std::printf("%-24s %10s %12s %8s %14s %7s %12s %12s %5s %9s %8s %10s %8s\n", "shader", "llvmpipe", "shadec",
                "/mesa", "shadec+trace", "N", "trace/none", "store bound", "n", "n/none", "n bound", "shadec 1T",
                "scaling");
  }
  std::vector<double> ratio_mesa, ratio_trace, ratio_sub, ratio_store, scaling, ratio_versus;
  int sub_bound_over_target = 0;  // shaders whose subsampled trace's store bound exceeds 1.5
  for (const std::string& shader : shaders) {
    const std::string name = fs::path(shader).stem().string();
    st::Program program;
    try {
      program = st::load_shader(shader).program;
    } catch (const std::exception& e) {
      std::printf("%-24s shadec cannot compile it:\n%s\n", name.c_str(), e.what());
      continue;
    }
    st::RenderRequest request = colour_only_request(time, threads, chunk, sigma);
    st::SceneSettings scene;  // the textures the shader's header names, for both renderers
    const std::array<std::string, 4> textures = st::tools::declared_textures(shader);
    for (size_t t = 0; t < textures.size(); ++t) scene.textures[t] = textures[t];
    st::Renderer plain(program, scene);
    if (plain_only) {
      std::vector<double> wall, cpu, wall1, cpu1, versus;
      for (int round = 0; round < rounds; ++round) {
        request.threads = threads;
        wall.push_back(median_render_ms(plain, request, kHeight, runs));
        cpu.push_back(g_cpu_ms);
        if (versus_chunk > 0) {
          st::RenderRequest other = request;
          other.chunk = versus_chunk;
          versus.push_back(median_render_ms(plain, other, kHeight, runs) / wall.back());
        }
        request.threads = 1;
        wall1.push_back(median_render_ms(plain, request, kHeight, runs));
        cpu1.push_back(g_cpu_ms);
      }
      std::printf("%-24s shadec %dT: wall %8.1f cpu %8.1f | 1T: wall %8.1f cpu %8.1f", name.c_str(), threads,
                  median(wall), median(cpu), median(wall1), median(cpu1));
      if (!versus.empty()) {
        ratio_versus.push_back(median(versus));
        std::printf(" | chunk %zu / %zu: %.2fx", versus_chunk, shown_chunk, ratio_versus.back());
      }
      std::printf("\n");
      std::fflush(stdout);
      continue;
    }
    st::tools::MesaSampling frame;
    frame.columns = frame.image_width = kWidth;
    frame.rows = frame.image_height = kHeight;
    frame.stride_x = frame.stride_y = 1;
    frame.time = time;

    st::Program traced = program;
    st::TracePipelineOptions full;
    full.strategy = "full";
    st::run_trace_passes(traced, full);
    const size_t channels = traced.trace.size();
    const size_t row_bytes = std::max<size_t>(channels, 1) * kWidth * sizeof(float);
    const int band_rows = int(std::clamp<size_t>(kTraceBytesPerPass / row_bytes, 1, kHeight));
    st::Renderer with_trace(traced, scene);
    // The trace training and inference use: the default passes to kDefaultTraceLength channels.
    st::Program subsampled = program;
    st::run_trace_passes(subsampled, st::TracePipelineOptions{});
    st::Renderer with_subsampled(subsampled, scene);

    std::vector<double> mesa_ms, plain_ms, plain1_ms, trace_ms, sub_ms, round_mesa, round_trace, round_sub, round_scaling;
    bool mesa_failed = false;
    for (int round = 0; round < rounds && !mesa_failed; ++round) {
      st::tools::MesaResult mesa = st::tools::run_mesa_render(mesa_render, shader, "llvmpipe", frame, runs, threads, textures);
      if (mesa.status != st::tools::MesaResult::Status::Ok || mesa.median_ms < 0) {
        std::printf("%-24s mesa_render failed: %s\n", name.c_str(), mesa.log.c_str());
        mesa_failed = true;
        break;
      }
      mesa_ms.push_back(mesa.median_ms);
      request.trace = false;
      request.threads = threads;
      plain_ms.push_back(median_render_ms(plain, request, kHeight, runs));
      request.threads = 1;
      plain1_ms.push_back(median_render_ms(plain, request, kHeight, runs));
      request.threads = threads;
      request.trace = true;
      trace_ms.push_back(median_render_ms(with_trace, request, band_rows, runs));
      sub_ms.push_back(median_render_ms(with_subsampled, request, kHeight, runs));
      round_mesa.push_back(plain_ms.back() / mesa_ms.back());
      round_trace.push_back(trace_ms.back() / plain_ms.back());
      round_sub.push_back(sub_ms.back() / plain_ms.back());
      round_scaling.push_back(plain1_ms.back() / plain_ms.back());
    }
    if (mesa_failed) continue;
    auto store_bound_of = [&](size_t planes) {  // 1 + the planes' write time / the render's
      return 1.0 + double(planes) * kWidth * kHeight * sizeof(float) / (bandwidth * 1e6) / median(plain_ms);
    };
    const double store_bound = store_bound_of(channels), sub_bound = store_bound_of(subsampled.trace.size());
    sub_bound_over_target += sub_bound > 1.5;
    ratio_mesa.push_back(median(round_mesa));
    ratio_trace.push_back(median(round_trace));
    ratio_sub.push_back(median(round_sub));
    ratio_store.push_back(median(trace_ms) / (store_bound * median(plain_ms)));
    scaling.push_back(median(round_scaling));
    std::printf("%-24s %10.1f %12.1f %7.2fx %14.1f %7zu %11.2fx %11.2fx %5zu %8.2fx %7.2fx %10.1f %7.2fx%s\n",
                name.c_str(), median(mesa_ms), median(plain_ms), ratio_mesa.back(), median(trace_ms), channels,
                ratio_trace.back(), store_bound, subsampled.trace.size(), ratio_sub.back(), sub_bound,
                median(plain1_ms), scaling.back(),
                band_rows < kHeight ? "  (trace in row bands)" : "");
    std::fflush(stdout);
  }
  if (!ratio_versus.empty())
    std::printf("median ratio chunk %zu / %zu: %.2fx\n", versus_chunk, shown_chunk, median(ratio_versus));
  if (!ratio_mesa.empty())
    std::printf("median ratios: shadec/llvmpipe %.2fx (target <= 1.0), full trace/no trace %.2fx, full trace/store "
                "bound %.2fx (target <= 1.25), subsampled trace/no trace %.2fx (target <= 1.5), scaling 1 -> %d "
                "threads %.2fx (target >= 1.8; meaningless unless the machine is idle)\n",
                median(ratio_mesa), median(ratio_trace), median(ratio_store), median(ratio_sub), threads, median(scaling));
  if (!ratio_mesa.empty())
    std::printf("subsampled trace: on %d of %zu shaders its store bound alone exceeds 1.5x\n", sub_bound_over_target,
                ratio_mesa.size());
  return 0;
}
