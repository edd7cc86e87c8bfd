// Executor speed per shader at 960x640, 1 sample per pixel (pixel centres), medians of
// N runs (default 5):
//   no trace (2 threads) | every candidate channel (no trace passes) | the trace passes
//   with strategy "full" (all channels that survive the reductions) | the default
//   passes (subsampled to 200), with the trace/no-trace ratios, and 1 -> 2 thread
//   scaling without trace.
// Traces are written to memory for every pixel; to keep memory bounded (tens of
// thousands of channels x 614400 pixels would not fit) the frame is run in tiles of
// whole rows and the planes are reused from tile to tile. Every mode uses the same tiles.
//
//   bench_executor_speed [--runs N] [--rows R] [--chunk C] [--trace-chunk C] [--no-trace-only] [--vmath] [SHADER.glsl ...]
// --no-trace-only times just the runs without trace (2 and 1 threads).
// --vmath times the transcendental kernels the conformance shaders lean on, and integer
// modulo by a broadcast value (ns per lane,
// one thread, 256-lane calls) and exits.
// Without shader arguments it runs shaders/conformance/*.glsl (from the repository root).
#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <string>
#include <vector>

#include "apps/lib/load_shader.h"
#include "compiler/passes/pipeline.h"
#include "runtime/exec_kernels.h"
#include "runtime/executor.h"
#include "runtime/vmath.h"

namespace {

constexpr int kWidth = 960, kHeight = 640;
size_t g_chunk = st::ExecutorOptions{}.chunk;
size_t g_trace_chunk = 0;  // ExecutorOptions::trace_chunk (0: its default)

struct Inputs {
  std::vector<std::vector<float>> storage;  // per input slot, per pixel (or 1 for uniforms)
};

// Per-pixel inputs of a full frame: fragCoord at pixel centres, Shadertoy uniforms, and
// plausible values for renderer-provided globals.
Inputs make_inputs(const st::Program& p) {
  Inputs in;
  const size_t count = size_t(kWidth) * kHeight;
  for (const st::InputSlot& s : p.inputs) {
    const bool uniform = s.kind == st::InputKind::Uniform;
    std::vector<float> v(uniform ? 1 : count);
    for (size_t i = 0; i < v.size(); ++i) {
      const float px = float(i % kWidth) + 0.5f, py = float(i / kWidth) + 0.5f;
      const float dir[3] = {(px - 480.0f) / 640.0f, (py - 320.0f) / 640.0f, 1.0f};
      const float inv = 1.0f / std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + 1.0f);
      const int c = std::clamp(s.component, 0, 2);
      float f = 0.0f;
      if (s.kind == st::InputKind::FragCoord) f = s.component == 0 ? px : py;
      else if (s.name == "iResolution") f = c == 0 ? float(kWidth) : (c == 1 ? float(kHeight) : 1.0f);
      else if (s.name == "iTime") f = 1.75f;
      else if (s.name == "iTimeDelta") f = 1.0f / 60.0f;
      else if (s.name.rfind("iChannelResolution", 0) == 0) f = c < 2 ? 256.0f : 1.0f;
      else if (s.name == "rayDir") f = dir[c] * inv;
      else if (s.name == "rayOrigin") f = c == 2 ? -4.0f : (c == 1 ? 0.5f : 0.0f);
      else if (s.name == "hitMask") f = 1.0f;
      else f = 0.25f * float(c + 1) + dir[0];
      uint32_t bits;
      std::memcpy(&bits, &f, 4);
      if (s.type == st::Type::I32 || s.type == st::Type::U32) bits = s.name == "iFrame" ? 42u : uint32_t(i);
      if (s.type == st::Type::Bool) bits = f != 0.0f;
      std::memcpy(&v[i], &bits, 4);
    }
    in.storage.push_back(std::move(v));
  }
  return in;
}

struct Mode {
  int threads = 2;
  bool trace = false;
};

struct Timing {
  double wall = 0, cpu = 0;  // seconds; cpu = this process's CPU time, all threads
};

double process_cpu_seconds() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// Wall and CPU seconds for one full frame, run tile by tile.
Timing frame_seconds(const st::Program& p, const Inputs& in, Mode mode, int rows,
                     std::vector<std::vector<float>>& trace_buffers, std::vector<std::vector<float>>& out_buffers) {
  st::Executor ex(p, {mode.threads, g_chunk, g_trace_chunk});
  const size_t tile = size_t(kWidth) * size_t(rows);
  const size_t count = size_t(kWidth) * kHeight;
  std::vector<float*> outs, traces;
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = process_cpu_seconds();
  for (size_t first = 0; first < count; first += tile) {
    const size_t n = std::min(tile, count - first);
    std::vector<const void*> ptrs;
    for (size_t s = 0; s < in.storage.size(); ++s)
      ptrs.push_back(p.inputs[s].kind == st::InputKind::Uniform ? in.storage[s].data()
                                                                  : in.storage[s].data() + first);
    outs.clear();
    for (auto& b : out_buffers) outs.push_back(b.data() + first);  // colour and aux: whole frame
    traces.clear();
    if (mode.trace)
      for (auto& b : trace_buffers) traces.push_back(b.data());  // trace: this tile's planes
    ex.run(n, ptrs, outs, traces);
  }
  return {std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
          process_cpu_seconds() - cpu_start};
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Median ns per lane of `kernel` over `xs`, in 256-lane calls.
double vmath_ns_per_lane(st::vm::UnaryKernel kernel, const std::vector<float>& xs, int runs) {
  std::vector<float> out(xs.size());
  std::vector<double> ns;
  for (int r = 0; r <= runs; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    for (size_t i = 0; i < xs.size(); i += 256) kernel(xs.data() + i, out.data() + i, std::min<size_t>(256, xs.size() - i));
    const double t = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
    if (r > 0) ns.push_back(t / double(xs.size()));  // the first run warms up
  }
  return median(ns);
}

// The same for a two-operand kernel.
double vmath_ns_per_lane(st::vm::BinaryKernel kernel, const std::vector<float>& as, const std::vector<float>& bs,
                         int runs) {
  std::vector<float> out(as.size());
  std::vector<double> ns;
  for (int r = 0; r <= runs; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    for (size_t i = 0; i < as.size(); i += 256)
      kernel(as.data() + i, bs.data() + i, out.data() + i, std::min<size_t>(256, as.size() - i));
    const double t = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
    if (r > 0) ns.push_back(t / double(as.size()));
  }
  return median(ns);
}

// The executor's i32 Mod kernel with a broadcast divisor (petal % 3), in the vmath
// kernels' signature (lanes hold int bits).
void imod_by_broadcast(const float* x, float* out, size_t n) {
  static const st::exec::Kernel mod = st::exec::select_kernel(st::Op::Mod, st::Type::I32, st::Type::I32);
  static const int32_t c = 3;
  static float scratch[3 * 256];
  st::exec::KernelArgs k;
  k.arg[0] = x;
  k.arg[1] = &c;
  k.scalar[1] = true;
  k.dst = out;
  k.n = n;
  k.scratch = scratch;
  mod(k);
}

int vmath_report(int runs) {
  const size_t n = size_t(1) << 20;
  std::vector<float> hash(n), hash_cells(n), hash_runs(n), angle(n), log_mixed(n), log_positive(n), gloss(n), exp_arg(n), specular(n), fractional(n);
  for (size_t i = 0; i < n; ++i) {
    hash[i] = float(i % 5003) * 17.3f;              // sine-hash sized arguments, all distinct
    hash_cells[i] = float((i / 16) % 5003) * 17.3f;  // ... repeated per 16 lanes (a lattice cell)
    angle[i] = float(i % 10007) * 0.00063f - 3.2f;  // angles in [-3.2, 3.1]
    log_mixed[i] = float(i % 1000) * 0.01f - 3.0f;  // 30% negative: log2(0.5 * log2(r)) for r < 2
    log_positive[i] = float(i % 1000) * 0.01f + 0.001f;
    gloss[i] = float(4 << (i % 5));                 // specular exponents 4 ... 64
    exp_arg[i] = float(i % 2000) * 0.01f - 10.0f;  // [-10, 10)
    specular[i] = std::max(float(i % 997) * (1.0f / 598.0f) - 2.0f / 3.0f, 0.0f);  // max(dot(n, h), 0)
    fractional[i] = float(i % 2500) * 0.001f + 0.5f + 1.0f / 1024.0f;
  }
  // ... in runs of 1 to 16 lanes (mean 8.5: 12% of lanes start a run, as in fbm_warp).
  for (size_t i = 0, cell = 0; i < n; ++cell)
    for (size_t k = 0, len = 1 + (cell * 2654435761u >> 7) % 16; k < len && i < n; ++k) hash_runs[i++] = float(cell % 5003) * 17.3f;
  std::printf("vmath kernels, ns per lane (median of %d, 1 thread, 256-lane calls)\n", runs);
  std::printf("  sin, hash arguments (|x| < 9e4), distinct   %6.2f\n", vmath_ns_per_lane(st::vm::sin, hash, runs));
  std::printf("  sin, hash arguments, 16-lane repeats        %6.2f\n", vmath_ns_per_lane(st::vm::sin, hash_cells, runs));
  std::printf("  sin, hash arguments, runs of 1-16 lanes     %6.2f\n", vmath_ns_per_lane(st::vm::sin, hash_runs, runs));
  std::printf("  cos, angles in [-3.2, 3.1]                  %6.2f\n", vmath_ns_per_lane(st::vm::cos, angle, runs));
  std::printf("  log2, 30%% of lanes negative                 %6.2f\n", vmath_ns_per_lane(st::vm::log2, log_mixed, runs));
  std::printf("  log2, positive                              %6.2f\n", vmath_ns_per_lane(st::vm::log2, log_positive, runs));
  std::printf("  exp, [-10, 10)                              %6.2f\n", vmath_ns_per_lane(st::vm::exp, exp_arg, runs));
  std::printf("  pow, (0, 10] ^ specular exponents           %6.2f\n",
              vmath_ns_per_lane(st::vm::pow, log_positive, gloss, runs));
  std::printf("  pow, max(dot, 0) (40%% +0) ^ 4 ... 64         %6.2f\n",
              vmath_ns_per_lane(st::vm::pow, specular, gloss, runs));
  std::printf("  pow, (0, 10] ^ non-integral [0.5, 3)        %6.2f\n",
              vmath_ns_per_lane(st::vm::pow, log_positive, fractional, runs));
  std::printf("  atan2, [-10, 10) / (0, 10]                  %6.2f\n",
              vmath_ns_per_lane(st::vm::atan2, exp_arg, log_positive, runs));
  // Cache-resident lanes, as the executor's slots are (1M lanes would time the memory).
  {
    const size_t hot = 16384;
    auto head = [&](const std::vector<float>& v) { return std::vector<float>(v.begin(), v.begin() + hot); };
    const std::vector<float> hx = head(log_positive), hs = head(specular), hg = head(gloss), hf = head(fractional),
                             ha = head(exp_arg);
    std::printf("  L2-hot pow, (0, 10] ^ 4 ... 64              %6.2f\n", vmath_ns_per_lane(st::vm::pow, hx, hg, 50 * runs));
    std::printf("  L2-hot pow, max(dot, 0) ^ 4 ... 64          %6.2f\n", vmath_ns_per_lane(st::vm::pow, hs, hg, 50 * runs));
    std::printf("  L2-hot pow, (0, 10] ^ non-integral          %6.2f\n", vmath_ns_per_lane(st::vm::pow, hx, hf, 50 * runs));
    std::printf("  L2-hot atan2                                %6.2f\n", vmath_ns_per_lane(st::vm::atan2, ha, hx, 50 * runs));
    const std::vector<float> hh = head(hash), hr = head(hash_runs);
    std::printf("  L2-hot sin, hash arguments, distinct        %6.2f\n", vmath_ns_per_lane(st::vm::sin, hh, 50 * runs));
    std::printf("  L2-hot sin, hash arguments, runs of 1-16    %6.2f\n", vmath_ns_per_lane(st::vm::sin, hr, 50 * runs));
    std::printf("  L2-hot log2, positive                       %6.2f\n", vmath_ns_per_lane(st::vm::log2, hx, 50 * runs));
    std::printf("  L2-hot exp                                  %6.2f\n", vmath_ns_per_lane(st::vm::exp, ha, 50 * runs));
    std::vector<float> unit(hot);
    for (size_t i = 0; i < hot; ++i) unit[i] = float(i % 1999) * (2.0f / 2000.0f) - 0.999f;  // (-1, 1)
    std::printf("  L2-hot atan, [-10, 10)                      %6.2f\n", vmath_ns_per_lane(st::vm::atan, ha, 50 * runs));
    std::printf("  L2-hot asin, (-1, 1)                        %6.2f\n", vmath_ns_per_lane(st::vm::asin, unit, 50 * runs));
    std::printf("  L2-hot acos, (-1, 1)                        %6.2f\n", vmath_ns_per_lane(st::vm::acos, unit, 50 * runs));
    std::printf("  L2-hot sqrt, (0, 10]                        %6.2f\n", vmath_ns_per_lane(st::vm::sqrt, hx, 50 * runs));
    std::printf("  L2-hot inversesqrt, (0, 10]                 %6.2f\n",
                vmath_ns_per_lane(st::vm::inversesqrt, hx, 50 * runs));
  }
  std::vector<float> ints(16384);
  for (size_t i = 0; i < ints.size(); ++i) ints[i] = std::bit_cast<float>(int32_t(i % 1000) - 500);
  std::printf("  executor i32 x %% 3 (broadcast), L2-hot       %6.2f\n", vmath_ns_per_lane(imod_by_broadcast, ints, 50 * runs));
  return 0;
}

struct Series {
  std::vector<double> wall, cpu;
  void add(Timing t) { wall.push_back(t.wall), cpu.push_back(t.cpu); }
  double w() const { return median(wall); }
  double c() const { return median(cpu); }
};

}  // namespace

int main(int argc, char** argv) {
  int runs = 5;
  int rows_override = 0;
  bool no_trace_only = false, vmath_only = false;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--runs" && i + 1 < argc) runs = std::max(1, std::atoi(argv[++i]));
    else if (a == "--rows" && i + 1 < argc) rows_override = std::max(1, std::atoi(argv[++i]));
    else if (a == "--no-trace-only") no_trace_only = true;
    else if (a == "--vmath") vmath_only = true;
    else if (a == "--chunk" && i + 1 < argc) g_chunk = size_t(std::max(1, std::atoi(argv[++i])));
    else if (a == "--trace-chunk" && i + 1 < argc) g_trace_chunk = size_t(std::max(1, std::atoi(argv[++i])));
    else files.push_back(a);
  }
  if (vmath_only) return vmath_report(runs);
  if (files.empty()) {
    const std::filesystem::path dir = "shaders/conformance";
    if (!std::filesystem::is_directory(dir)) {
      std::fprintf(stderr, "bench_executor_speed: no %s here; run from the repository root or name shaders\n",
                   dir.c_str());
      return 1;
    }
    for (const auto& e : std::filesystem::directory_iterator(dir))
      if (e.path().extension() == ".glsl") files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
  }

  std::printf("executor speed, %dx%d, 1 spp, chunk %zu, median of %d runs (seconds per frame)\n", kWidth, kHeight,
              g_chunk, runs);
  std::printf("wall: elapsed seconds; cpu: CPU seconds of this process (all threads), robust to a loaded machine\n");
  std::printf("%-24s %6s | %15s | %21s | %21s | %21s | %9s %7s\n", "", "", "no trace, 2T", "all candidates, 2T",
              "passes 'full', 2T", "passes default, 2T", "1T", "scaling");
  std::printf("%-24s %6s | %7s %7s | %5s %7s %7s | %5s %7s %7s | %5s %7s %7s | %9s %7s\n", "shader", "nodes", "wall",
              "cpu", "chans", "wall x", "cpu x", "chans", "wall x", "cpu x", "chans", "wall x", "cpu x", "wall",
              "1T/2T");
  for (const std::string& file : files) {
    st::Program full;
    try {
      full = st::load_shader(file).program;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s\n", e.what());
      continue;
    }
    st::Program reduced = full, passes_full = full;
    st::run_trace_passes(reduced);
    st::TracePipelineOptions keep_all;
    keep_all.strategy = "full";
    st::run_trace_passes(passes_full, keep_all);
    const Inputs in = make_inputs(full);

    size_t out_planes = 0;
    for (const st::Output& o : full.outputs) out_planes += o.components.size();
    std::vector<std::vector<float>> outs(out_planes, std::vector<float>(size_t(kWidth) * kHeight));
    // Tile height so that the trace planes of one tile stay near 256 MiB.
    const size_t channels = std::max<size_t>(1, full.trace.size());
    int rows = rows_override ? rows_override
                             : std::clamp(int((256u << 20) / (channels * 4 * kWidth)), 1, kHeight);
    std::vector<std::vector<float>> trace_full(full.trace.size(), std::vector<float>(size_t(kWidth) * rows));
    std::vector<std::vector<float>> trace_reduced(reduced.trace.size(), std::vector<float>(size_t(kWidth) * rows));
    std::vector<std::vector<float>> trace_passes(passes_full.trace.size(), std::vector<float>(size_t(kWidth) * rows));

    Series none2, none1, with_full, with_reduced, with_passes;
    for (int r = 0; r < runs; ++r) {
      none2.add(frame_seconds(full, in, {2, false}, rows, trace_full, outs));
      if (no_trace_only) {
        none1.add(frame_seconds(full, in, {1, false}, rows, trace_full, outs));
        continue;
      }
      with_full.add(frame_seconds(full, in, {2, true}, rows, trace_full, outs));
      with_reduced.add(frame_seconds(reduced, in, {2, true}, rows, trace_reduced, outs));
      with_passes.add(frame_seconds(passes_full, in, {2, true}, rows, trace_passes, outs));
      none1.add(frame_seconds(full, in, {1, false}, rows, trace_full, outs));
    }
    if (no_trace_only) {
      std::printf("%-24s %6zu | %7.4f %7.4f | 1T %7.4f  1T/2T %5.2f\n", std::filesystem::path(file).filename().c_str(),
                  full.graph.size(), none2.w(), none2.c(), none1.w(), none1.w() / none2.w());
      continue;
    }
    std::printf("%-24s %6zu | %7.4f %7.4f | %5zu %7.2f %7.2f | %5zu %7.2f %7.2f | %5zu %7.2f %7.2f | %9.4f %7.2f\n",
                std::filesystem::path(file).filename().c_str(), full.graph.size(), none2.w(), none2.c(),
                full.trace.size(), with_full.w() / none2.w(), with_full.c() / none2.c(), passes_full.trace.size(),
                with_passes.w() / none2.w(), with_passes.c() / none2.c(), reduced.trace.size(),
                with_reduced.w() / none2.w(), with_reduced.c() / none2.c(), none1.w(), none1.w() / none2.w());
    std::fflush(stdout);
  }
  return 0;
}
