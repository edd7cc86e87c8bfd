// bf16 inference on trained models (issue 18): how far bf16 moves the denoised image from the
// fp32 one, and what it saves. For each model, the first N test images of the similar set are
// denoised as `infer --precision fp32` and `--precision bf16` do (same view, same 1-spp seed);
// printed per model: the PSNR of the bf16 output against the fp32 output (outputs clipped to
// [0, 1], data range 1: the lowest and the median over the images), the largest absolute
// difference, and the median network and end-to-end times of both, measured alternately in
// one process.
//
// usage: bench_bf16_inference [--images N=4] [--threads T=2] [MODEL_DIR...]
//   default models: experiments/denoise/runs/cpu/<shader>/{trace,rgbx}-s1 that have a checkpoint
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "apps/lib/learn/dataset.h"
#include "apps/lib/image/metrics.h"
#include "apps/lib/learn/evaluation.h"
#include "apps/lib/learn/model_dir.h"
#include "nn/conv_kernel_bf16.h"

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? NAN : v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

std::vector<std::string> default_models() {
  std::vector<std::string> dirs;
  const std::filesystem::path root = std::string(SHADETRACE_SOURCE_DIR) + "/experiments/denoise/runs/cpu";
  std::error_code ec;
  for (const auto& shader : std::filesystem::directory_iterator(root, ec))
    for (const char* run : {"trace-s1", "rgbx-s1"}) {
      const std::string dir = (shader.path() / run).string();
      if (!st::ModelDir{dir}.checkpoint_to_run().empty()) dirs.push_back(dir);
    }
  std::sort(dirs.begin(), dirs.end());
  return dirs;
}

}  // namespace

int main(int argc, char** argv) {
  int images = 4, threads = 2;
  std::vector<std::string> models;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--images") && i + 1 < argc)
      images = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc)
      threads = std::max(1, std::atoi(argv[++i]));
    else
      models.push_back(argv[i]);
  }
  if (!st::kernel::bf16_available()) {
    std::printf("bench_bf16_inference: this CPU has no AVX-512 BF16; nothing to compare\n");
    return 0;
  }
  if (models.empty()) models = default_models();
  if (models.empty()) {
    std::fprintf(stderr, "bench_bf16_inference: no model directories given or found\n");
    return 1;
  }
  std::printf("%-44s %6s %10s %10s %9s %9s %9s %7s %9s %9s\n", "model", "images", "min dB", "median dB", "max |d|",
              "fp32 ms", "bf16 ms", "ratio", "e2e fp32", "e2e bf16");
  std::vector<double> all_min, ratios, e2e_ratios;
  for (const std::string& dir : models) {
    try {
      const st::LoadedDenoiser fp32(dir, "", threads, st::Precision::Fp32), bf16(dir, "", threads, st::Precision::Bf16);
      if (fp32.temporal()) {
        std::printf("%-44s skipped: a temporal model (infer --frames)\n", dir.c_str());
        continue;
      }
      const auto views = st::test_views(fp32.scene(), fp32.config(), "similar");
      const int n = std::min(images, int(views.size()));
      std::vector<double> psnr, net32, net16, e2e32, e2e16;
      double worst = 0;
      for (int i = -1; i < n; ++i) {  // image -1: a warm-up of both
        const int v = std::max(i, 0);
        const uint64_t seed = st::derive_seed(fp32.config().data_seed, "test-input", st::test_view_id("similar", v));
        const auto a = fp32.denoise(views[size_t(v)], seed);
        const auto b = bf16.denoise(views[size_t(v)], seed);
        if (i < 0) continue;
        for (size_t k = 0; k < a.output.size(); ++k) worst = std::max(worst, double(std::abs(a.output[k] - b.output[k])));
        const int W = fp32.window().width, H = fp32.window().height;
        psnr.push_back(st::psnr({a.output, W, H}, {b.output, W, H}));
        net32.push_back(a.network_seconds * 1e3);
        net16.push_back(b.network_seconds * 1e3);
        e2e32.push_back(a.total_seconds() * 1e3);
        e2e16.push_back(b.total_seconds() * 1e3);
      }
      const double lowest = *std::min_element(psnr.begin(), psnr.end());
      all_min.push_back(lowest);
      ratios.push_back(median(net16) / median(net32));
      e2e_ratios.push_back(median(e2e16) / median(e2e32));
      std::printf("%-44s %6d %10.2f %10.2f %9.5f %9.1f %9.1f %6.2fx %9.1f %9.1f\n", dir.c_str(), n, lowest, median(psnr),
                  worst, median(net32), median(net16), ratios.back(), median(e2e32), median(e2e16));
    } catch (const std::exception& e) {
      std::printf("%-44s failed: %s\n", dir.c_str(), e.what());
    }
  }
  if (all_min.empty()) return 1;
  std::printf("over %zu models: lowest PSNR of bf16 against fp32 %.2f dB (target >= 45); network time bf16/fp32 "
              "median %.2fx, end to end %.2fx (threads %d)\n",
              all_min.size(), *std::min_element(all_min.begin(), all_min.end()), median(ratios), median(e2e_ratios),
              threads);
  return 0;
}
