// SPDX-License-Identifier: MIT
// Speed and memory of the nn core on the paper's network (issue 5). Prints one table of
// medians. Usage: bench_nn_speed [repetitions=5] [threads=2]
//
// Cases: inference on a full image (input 1x200x672x992 with the 16-pixel margin, valid
// padding -> 640x960 output, as the reference renders it), training steps (forward, L2 loss,
// backward, Adam) with same padding on 1x200x128x128 and 4x200x96x96, the same with N = 20, and
// the peak memory of a training step on 1x200x320x320 (measured first, in a fresh process state).
// GFLOP/s counts 2 flops per multiply-add; a training step is forward + weight gradients + input
// gradients (all layers but the first). Peak = 2 FMAs per cycle per core on vectors of the
// kernels in use (16 lanes for AVX-512, 8 for the generic kernels on AVX2), measured below.
// When python3 imports torch, the same cases run in PyTorch (best configuration, same threads)
// in the same process run, and the table adds its medians and our/PyTorch ratio. Where the CPU
// has AVX-512 BF16 (nn/bf16_net.h), the inference cases also run in bf16, ours and PyTorch's,
// and the bf16 rows are compared with PyTorch's best inference time, fp32 or bf16.
// ST_NN_LAYERS=1 adds a per-layer forward breakdown of the inference case; ST_NN_TRAIN_LAYERS=1
// a per-layer forward/backward breakdown of the N = 20 training steps (layer by layer, unfused;
// then exits); ST_NN_TRAIN_ONLY=1 times only our training steps (then exits); ST_NN_BF16_ONLY=1
// only our bf16 inference, with and without Winograd (then exits).
#include <immintrin.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <thread>
#include <vector>

#include "nn/adam.h"
#include "nn/bf16_net.h"
#include "nn/conv_kernel_bf16.h"
#include "nn/loss.h"
#include "nn/model.h"
#include "nn/parallel.h"
#include "nn/simd.h"

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// 12 independent accumulator chains of FMAs on vectors of L lanes: enough to cover the FMA
// latency on two ports. Named variables, not an array: GCC keeps an array of vectors in memory.
// Compiled for the ISA of the kernels that run (nn/simd.h), so the peak is theirs.
#define ST_FMA_LOOP(V, SET1, FMA, ADD, STORE)                                                           \
  V a0 = SET1(0.f), a1 = SET1(1e-3f), a2 = SET1(2e-3f), a3 = SET1(3e-3f), a4 = SET1(4e-3f), a5 = SET1(5e-3f), \
    a6 = SET1(6e-3f), a7 = SET1(7e-3f), a8 = SET1(8e-3f), a9 = SET1(9e-3f), a10 = SET1(1e-2f), a11 = SET1(1.1e-2f); \
  const V m = SET1(0.999999f), b = SET1(1e-7f);                                                           \
  for (long it = 0; it < iterations; ++it) {                                                              \
    a0 = FMA(a0, m, b); a1 = FMA(a1, m, b); a2 = FMA(a2, m, b); a3 = FMA(a3, m, b);                       \
    a4 = FMA(a4, m, b); a5 = FMA(a5, m, b); a6 = FMA(a6, m, b); a7 = FMA(a7, m, b);                       \
    a8 = FMA(a8, m, b); a9 = FMA(a9, m, b); a10 = FMA(a10, m, b); a11 = FMA(a11, m, b);                   \
  }                                                                                                       \
  const V s = ADD(ADD(ADD(a0, a1), ADD(a2, a3)), ADD(ADD(ADD(a4, a5), ADD(a6, a7)), ADD(ADD(a8, a9), ADD(a10, a11)))); \
  alignas(64) float lanes[sizeof(V) / 4];                                                                 \
  STORE(lanes, s);                                                                                        \
  double total = 0;                                                                                       \
  for (float v : lanes) total += v;                                                                       \
  return total;

__attribute__((target("avx512f"))) double fma_loop_avx512(long iterations) {
  ST_FMA_LOOP(__m512, _mm512_set1_ps, _mm512_fmadd_ps, _mm512_add_ps, _mm512_store_ps)
}
__attribute__((target("avx2,fma"))) double fma_loop_avx2(long iterations) {
  ST_FMA_LOOP(__m256, _mm256_set1_ps, _mm256_fmadd_ps, _mm256_add_ps, _mm256_store_ps)
}
#undef ST_FMA_LOOP

int fma_lanes() { return st::kernel::active_isa() == st::kernel::Isa::Avx512 ? 16 : 8; }
double fma_loop(long iterations) {
  return fma_lanes() == 16 ? fma_loop_avx512(iterations) : fma_loop_avx2(iterations);
}

// Peak GFLOP/s with `threads` threads running the FMA loop at once (median of 3).
double measure_peak(int threads) {
  const long iterations = 40'000'000;
  std::vector<double> runs;
  for (int r = 0; r < 3; ++r) {
    std::atomic<double> sink{0};
    auto t0 = Clock::now();
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) pool.emplace_back([&] { sink.store(fma_loop(iterations)); });
    for (auto& t : pool) t.join();
    const double s = seconds_since(t0);
    runs.push_back(double(threads) * iterations * 12 * fma_lanes() * 2 / s / 1e9);
  }
  return median(runs);
}

st::Tensor random_input(int n, int c, int h, int w) {
  st::Tensor t(n, c, h, w);
  uint32_t state = 12345;
  for (size_t i = 0; i < t.size(); ++i) {
    state = state * 1664525u + 1013904223u;
    t.data()[i] = float(state >> 8) / float(1 << 24) * 2 - 1;
  }
  return t;
}

long peak_rss_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024;
}

double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// Wall-clock median and minimum, and the process CPU time per run (all threads): on a shared
// machine the minimum and CPU time show what the code does when it gets the cores.
struct Row {
  std::string name;
  double ms, min_ms, cpu_ms, gflops;
};

template <typename Fn>
Row time_runs(const char* name, int reps, double flops, Fn run) {
  run();  // warm-up: buffers, pool threads
  std::vector<double> times;
  const double cpu0 = process_cpu_seconds();
  for (int r = 0; r < reps; ++r) {
    auto t0 = Clock::now();
    run();
    times.push_back(seconds_since(t0) * 1e3);
  }
  const double cpu_ms = (process_cpu_seconds() - cpu0) * 1e3 / reps;
  const double ms = median(times);
  return {name, ms, *std::min_element(times.begin(), times.end()), cpu_ms, flops / (ms * 1e-3) / 1e9};
}

double train_step_ms(st::DenoiseNet& net, st::Adam& adam, const st::Tensor& x, const st::Tensor& target) {
  auto t0 = Clock::now();
  st::Tensor y = net.forward(x);
  st::LossResult loss = st::l2_loss(y, target);
  adam.zero_grad();
  net.backward(loss.grad);
  adam.step();
  return seconds_since(t0) * 1e3;
}

// The network the training cases time: same padding, Xavier initialisation.
st::DenoiseNetConfig training_config(int input_channels) {
  st::DenoiseNetConfig config;
  config.input_channels = input_channels;
  config.padding = st::Padding::Same;
  config.init = st::InitScheme::Xavier;
  return config;
}

Row train_case(const char* name, int n, int c, int h, int w, int reps) {
  st::DenoiseNet net(training_config(c));
  st::Adam adam(net.parameters());
  st::Tensor x = random_input(n, c, h, w), target = random_input(n, 3, h, w);
  const double fwd = net.forward_macs(n, h, w);
  const auto& first = static_cast<const st::Conv2d&>(net.layers().layer(0));
  const double macs = 3 * fwd - first.forward_macs(n, h, w);  // no input gradient for layer 1
  return time_runs(name, reps, 2 * macs, [&] { train_step_ms(net, adam, x, target); });
}

// How an inference case runs: fp32, bf16 (with Winograd for the 3x3 layers, the default), or
// bf16 with every layer direct (what Winograd is measured against).
enum class Mode { Fp32, Bf16, Bf16Direct };

Row inference_case(const char* name, int c, int reps, Mode mode = Mode::Fp32) {
  st::DenoiseNetConfig config;
  config.input_channels = c;
  config.padding = st::Padding::Valid;
  config.init = st::InitScheme::Xavier;
  st::DenoiseNet net(config);
  st::Tensor x = random_input(1, c, 640 + 32, 960 + 32);
  const double flops = 2 * net.forward_macs(1, 640 + 32, 960 + 32);
  if (mode == Mode::Fp32) return time_runs(name, reps, flops, [&] { net.infer(x); });
  const st::Bf16DenoiseNet half(net, st::Bf16DenoiseNet::default_fp32_layers(net), mode == Mode::Bf16);
  return time_runs(name, reps, flops, [&] { half.infer(x); });
}

// The identical network in PyTorch, in its best CPU configuration (issue 5): channels-last
// tensors, THP_MEM_ALLOC_ENABLE=1 (2 MB pages, set in the environment by the caller),
// torch.set_num_threads, inference_mode for inference; the training step is forward, MSE,
// backward and Adam like ours. Prints one median per case, in the order of our rows.
const char* kTorchScript = R"PY(
import sys, time, statistics
import torch, torch.nn as nn
reps, threads = int(sys.argv[1]), int(sys.argv[2])
torch.set_num_threads(threads)
torch.manual_seed(0)
def net(n, padding):
    layers = []
    def conv(i, o, k, d, bias, act):
        layers.append(nn.Conv2d(i, o, k, dilation=d, padding=0 if padding == 'valid' else d * (k // 2), bias=bias))
        if act: layers.append(nn.LeakyReLU(0.2))
    conv(n, 48, 1, 1, False, False)
    for _ in range(3): conv(48, 48, 1, 1, True, True)
    for d in (1, 2, 4, 8, 1): conv(48, 48, 3, d, True, True)
    for _ in range(3): conv(48, 48, 1, 1, True, True)
    conv(48, 3, 1, 1, True, False)
    return nn.Sequential(*layers).to(memory_format=torch.channels_last)
def timed(fn):
    fn()
    t = []
    for _ in range(reps):
        t0 = time.perf_counter(); fn(); t.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(t)
for c in (200, 20):
    m = net(c, 'valid').eval()
    x = torch.rand(1, c, 672, 992).to(memory_format=torch.channels_last)
    def run():
        with torch.inference_mode(): m(x)
    print(timed(run), flush=True)
for b, c, h in ((1, 200, 128), (4, 200, 96), (1, 20, 128), (4, 20, 96)):
    m = net(c, 'same').train()
    opt = torch.optim.Adam(m.parameters(), lr=1e-4)
    x = torch.rand(b, c, h, h).to(memory_format=torch.channels_last)
    t = torch.rand(b, 3, h, h).to(memory_format=torch.channels_last)
    def step():
        opt.zero_grad(set_to_none=True)
        torch.mean((m(x) - t) ** 2).backward()
        opt.step()
    print(timed(step), flush=True)
if len(sys.argv) > 3:  # bf16 inference: weights and input in bf16, and fp32 under autocast; the faster
    for c in (200, 20):
        m = net(c, 'valid').eval()
        x = torch.rand(1, c, 672, 992).to(memory_format=torch.channels_last)
        mb, xb = m.to(torch.bfloat16), x.to(torch.bfloat16)
        def run_bf16():
            with torch.inference_mode(): mb(xb)
        m = net(c, 'valid').eval()
        def run_autocast():
            with torch.inference_mode(), torch.autocast('cpu', dtype=torch.bfloat16): m(x)
        print(min(timed(run_bf16), timed(run_autocast)), flush=True)
)PY";

// Runs kTorchScript; returns its medians (ms), empty when python3 cannot import torch.
std::vector<double> torch_times(int reps, int threads, bool bf16) {
  std::vector<double> ms;
  if (std::system("python3 -c 'import torch' > /dev/null 2>&1") != 0) return ms;
  char path[] = "/tmp/st_nn_speed_torch_XXXXXX";
  const int fd = mkstemp(path);
  if (fd < 0) return ms;
  const std::string script = kTorchScript;
  const bool written = write(fd, script.data(), script.size()) == ssize_t(script.size());
  close(fd);
  if (written) {
    const std::string cmd = "THP_MEM_ALLOC_ENABLE=1 python3 " + std::string(path) + " " + std::to_string(reps) + " " +
                            std::to_string(threads) + (bf16 ? " bf16" : "");
    if (FILE* p = popen(cmd.c_str(), "r")) {
      double v;
      while (std::fscanf(p, "%lf", &v) == 1) ms.push_back(v);
      pclose(p);
    }
  }
  unlink(path);
  return ms;
}

// Per-layer forward times of the inference case, layer by layer (no 1x1 fusion), so the table
// shows where the time goes.
void layer_breakdown(int reps) {
  st::DenoiseNetConfig config;
  config.padding = st::Padding::Valid;
  config.init = st::InitScheme::Xavier;
  st::DenoiseNet net(config);
  st::Tensor x = random_input(1, 200, 640 + 32, 960 + 32);
  std::printf("per-layer forward, 1x200x672x992 valid (unfused):\n");
  double total = 0;
  for (size_t i = 0; i < net.layers().size(); ++i) {
    auto& conv = static_cast<st::Conv2d&>(net.layers().layer(i));
    st::Tensor y;
    Row r = time_runs(conv.describe().c_str(), reps, 2 * conv.forward_macs(x.n(), x.h(), x.w()),
                      [&] { y = conv.forward(x, false); });
    std::printf("  %-40s %8.1f ms %7.1f GFLOP/s\n", r.name.c_str(), r.ms, r.gflops);
    total += r.ms;
    x = std::move(y);
  }
  std::printf("  %-40s %8.1f ms\n", "sum", total);
}

// Per-layer times of a training step (same padding, Xavier): forward, backward (mask, weight and
// input gradients), loss and Adam, medians over `reps` steps after a warm-up step. Wall time
// and process CPU time (with 1 thread the CPU time is the work, whatever else the machine runs).
void train_breakdown(int n, int c, int h, int w, int reps) {
  st::DenoiseNet net(training_config(c));
  st::Adam adam(net.parameters());
  const st::Tensor x = random_input(n, c, h, w), target = random_input(n, 3, h, w);
  const size_t layers = net.layers().size();
  // [layer][forward, backward][wall, cpu] per step
  std::vector<std::vector<double>> times(layers * 4);
  std::vector<double> rest_ms, total_ms, total_cpu;
  struct Stamp {
    Clock::time_point wall = Clock::now();
    double cpu = process_cpu_seconds();
  };
  auto lap = [](Stamp& s, std::vector<double>* wall, std::vector<double>* cpu) {
    Stamp now;
    if (wall) wall->push_back(std::chrono::duration<double>(now.wall - s.wall).count() * 1e3);
    if (cpu) cpu->push_back((now.cpu - s.cpu) * 1e3);
    s = now;
  };
  rusage u0{};
  for (int r = 0; r <= reps; ++r) {
    if (r == 1) getrusage(RUSAGE_SELF, &u0);
    auto slot = [&](size_t i, int k) { return r ? &times[i * 4 + k] : nullptr; };
    const Stamp step;
    Stamp s;
    std::vector<st::Tensor> act{x};
    for (size_t i = 0; i < layers; ++i) {
      act.push_back(net.layers().layer(i).forward(act.back(), true));
      lap(s, slot(i, 0), slot(i, 1));
    }
    st::LossResult loss = st::l2_loss(act.back(), target);
    adam.zero_grad();
    st::Tensor g = loss.grad;
    double rest = std::chrono::duration<double, std::milli>(Clock::now() - s.wall).count();
    s = Stamp();
    for (size_t i = layers; i-- > 0;) {
      g = net.layers().layer(i).backward(act[i], act[i + 1], g, i > 0);
      act.pop_back();
      lap(s, slot(i, 2), slot(i, 3));
    }
    adam.step();
    rest += std::chrono::duration<double, std::milli>(Clock::now() - s.wall).count();
    if (r) {
      rest_ms.push_back(rest);
      Stamp end;
      total_ms.push_back(std::chrono::duration<double>(end.wall - step.wall).count() * 1e3);
      total_cpu.push_back((end.cpu - step.cpu) * 1e3);
    }
  }
  rusage u1{};
  getrusage(RUSAGE_SELF, &u1);
  std::printf("per-layer training step %dx%dx%dx%d same, %d threads (medians of %d, %.0f page faults per step):\n", n,
              c, h, w, st::nn_threads(), reps, double(u1.ru_minflt - u0.ru_minflt) / reps);
  std::printf("  %-40s %9s %9s %9s %9s\n", "layer", "fwd ms", "fwd cpu", "bwd ms", "bwd cpu");
  double sum[4] = {};
  for (size_t i = 0; i < layers; ++i) {
    std::printf("  %-40s", net.layers().layer(i).describe().c_str());
    for (int k = 0; k < 4; ++k) {
      const double m = median(times[i * 4 + k]);
      sum[k] += m;
      std::printf(" %9.2f", m);
    }
    std::printf("\n");
  }
  std::printf("  %-40s %9.2f %9.2f %9.2f %9.2f\n", "sum", sum[0], sum[1], sum[2], sum[3]);
  std::printf("  loss, zero_grad, Adam %.2f ms; step %.1f ms wall (min %.1f), %.1f ms cpu\n", median(rest_ms),
              median(total_ms), *std::min_element(total_ms.begin(), total_ms.end()), median(total_cpu));
}

}  // namespace

int main(int argc, char** argv) {
  const int reps = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
  const int threads = argc > 2 ? std::max(1, std::atoi(argv[2])) : 2;
  st::set_nn_threads(threads);

  if (std::getenv("ST_NN_TRAIN_ONLY")) {  // just our four training rows: quick A/B runs
    for (const Row& r : {train_case("train step 1x200x128x128 same", 1, 200, 128, 128, reps),
                         train_case("train step 4x200x96x96 same", 4, 200, 96, 96, reps),
                         train_case("train step 1x20x128x128 same", 1, 20, 128, 128, reps),
                         train_case("train step 4x20x96x96 same", 4, 20, 96, 96, reps)})
      std::printf("%-42s median %7.1f ms  min %7.1f ms  cpu %7.1f ms\n", r.name.c_str(), r.ms, r.min_ms, r.cpu_ms);
    return 0;
  }
  if (std::getenv("ST_NN_TRAIN_LAYERS")) {
    train_breakdown(1, 20, 128, 128, reps);
    train_breakdown(4, 20, 96, 96, reps);
    return 0;
  }
  if (std::getenv("ST_NN_BF16_ONLY")) {  // our bf16 inference rows alone, Winograd and direct alternately
    if (!st::kernel::bf16_available()) return std::printf("no AVX-512 BF16 on this CPU\n"), 0;
    for (int c : {200, 20})
      for (int round = 0; round < 2; ++round)
        for (Mode mode : {Mode::Bf16, Mode::Bf16Direct}) {
          const Row r = inference_case(mode == Mode::Bf16 ? "bf16" : "bf16 direct", c, reps, mode);
          std::printf("N=%-3d %-12s median %7.1f ms, min %7.1f ms\n", c, r.name.c_str(), r.ms, r.min_ms);
        }
    return 0;
  }
  // Memory first, while the process has not yet touched the large inference buffers.
  {
    st::DenoiseNetConfig config;
    config.padding = st::Padding::Valid;
    st::DenoiseNet net(config);
    st::Adam adam(net.parameters());
    st::Tensor x = random_input(1, 200, 352, 352), target = random_input(1, 3, 320, 320);
    const long before = peak_rss_mib();
    const double ms = train_step_ms(net, adam, x, target);
    std::printf("peak RSS of a training step on 1x200x352x352 (valid, 320x320 output): %ld MiB "
                "(%ld MiB before the step; target <= 2048), step %.0f ms\n",
                peak_rss_mib(), before, ms);
  }

  if (std::getenv("ST_NN_LAYERS")) layer_breakdown(reps);
  const double peak = measure_peak(threads);
  std::printf("kernels: %s (SHADETRACE_SIMD=generic forces the generic ones)\n",
              st::kernel::isa_name(st::kernel::active_isa()));
  std::vector<Row> rows;
  rows.push_back(inference_case("inference 1x200x672x992 valid -> 640x960", 200, reps));
  rows.push_back(inference_case("inference 1x20x672x992 valid -> 640x960", 20, reps));
  rows.push_back(train_case("train step 1x200x128x128 same", 1, 200, 128, 128, reps));
  rows.push_back(train_case("train step 4x200x96x96 same", 4, 200, 96, 96, reps));
  rows.push_back(train_case("train step 1x20x128x128 same", 1, 20, 128, 128, reps));
  rows.push_back(train_case("train step 4x20x96x96 same", 4, 20, 96, 96, reps));
  const bool bf16 = st::kernel::bf16_available();
  if (bf16) {
    rows.push_back(inference_case("inference 1x200 bf16", 200, reps, Mode::Bf16));
    rows.push_back(inference_case("inference 1x20 bf16", 20, reps, Mode::Bf16));
  }

  std::vector<double> torch = torch_times(reps, threads, bf16);
  const bool with_torch = torch.size() == rows.size();
  // Our bf16 rows against PyTorch's best inference of the same shape: fp32 or bf16.
  std::vector<double> torch_bf16;
  if (with_torch && bf16)
    for (size_t i = 0; i < 2; ++i) {
      torch_bf16.push_back(torch[6 + i]);
      torch[6 + i] = std::min(torch[6 + i], torch[i]);
    }
  // The bf16 rows without Winograd, against the same PyTorch times: what Winograd gains.
  if (bf16) {
    rows.push_back(inference_case("inference 1x200 bf16, all direct", 200, reps, Mode::Bf16Direct));
    rows.push_back(inference_case("inference 1x20 bf16, all direct", 20, reps, Mode::Bf16Direct));
    if (with_torch) torch.insert(torch.end(), {torch[6], torch[7]});
  }
  double load[3] = {0, 0, 0};
  getloadavg(load, 3);
  std::printf("threads %d, repetitions %d, measured FMA peak %.0f GFLOP/s, load average %.1f\n", threads, reps, peak,
              load[0]);
  std::printf("%-42s %10s %8s %8s %9s %8s", "case", "median ms", "min ms", "cpu ms", "GFLOP/s", "of peak");
  if (with_torch) std::printf(" %10s %9s", "torch ms", "ours/pt");
  std::printf("\n");
  for (size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    std::printf("%-42s %10.1f %8.1f %8.1f %9.1f %7.1f%%", r.name.c_str(), r.ms, r.min_ms, r.cpu_ms, r.gflops,
                100 * r.gflops / peak);
    if (with_torch) std::printf(" %10.1f %8.2fx", torch[i], r.ms / torch[i]);
    std::printf("\n");
  }
  std::printf("GFLOP/s and of-peak use the median wall time (of the fp32 FMA peak, also for bf16 rows); "
              "ours/pt < 1 means we are faster.\n");
  if (bf16 && with_torch)
    std::printf("bf16 rows: the torch column is PyTorch's best inference of the shape (fp32 channels-last, bf16 "
                "weights and input, or fp32 under bf16 autocast); bf16 alone: %.1f ms and %.1f ms\n",
                torch_bf16[0], torch_bf16[1]);
  if (!bf16) std::printf("bf16 rows skipped: this CPU has no AVX-512 BF16\n");
  if (!with_torch) std::printf("PyTorch column skipped: python3 cannot import torch (or its run failed)\n");
  // The issue quotes absolute PyTorch times; print what they would ask of direct convolution.
  const auto share_of_peak = [&](const Row& r, double target_ms) { return 100 * r.gflops * r.ms / target_ms / peak; };
  std::printf("issue 5's quoted PyTorch times: inference 1x200 <= 440 ms (%.0f%% of the FMA peak for its %.0f GFLOP), "
              "train step 1x200x128x128 <= 45 ms (%.0f%% of peak)\n",
              share_of_peak(rows[0], 440), rows[0].gflops * rows[0].ms / 1e3, share_of_peak(rows[2], 45));
  return 0;
}
