#include "apps/lib/learn/importance_command.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "apps/lib/atomic_file.h"
#include "apps/lib/cli.h"
#include "apps/lib/learn/dataset.h"
#include "apps/lib/learn/evaluation.h"
#include "apps/lib/learn/importance.h"
#include "apps/lib/learn/importance_file.h"
#include "apps/lib/learn/reference_cache.h"
#include "apps/lib/output_paths.h"
#include "apps/lib/progress.h"

namespace st {
namespace {

std::string plot_path(const InferOptions& o) {
  if (!o.importance_plot.empty()) return o.importance_plot;
  return std::filesystem::path(o.importance).replace_extension(".png").string();
}

void refuse_before_work(const InferOptions& o) {
  const std::pair<const char*, const std::string*> denoising[] = {
      {"-o", &o.out},           {"--png", &o.png},          {"--ref", &o.ref},
      {"--baseline", &o.baseline}, {"--side-by-side", &o.side_png}, {"--metrics-json", &o.metrics_json},
      {"--metrics-csv", &o.metrics_csv}};
  for (const auto& [flag, value] : denoising)
    if (!value->empty())
      throw UsageError(std::string(flag) + " belongs to denoising; --importance writes only the importance file and "
                       "its chart (test references come from --ref-cache or are rendered)");
  std::vector<std::string> inputs = {o.shader};
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(o.model, ec)) inputs.push_back(entry.path().string());
  check_output_files({{"--importance", o.importance, ".txt"}, {"--importance-plot", plot_path(o), ".png"}}, inputs);
}

struct ScoredView {
  CameraSample view;
  uint64_t id = 0;
  std::string name;  // "similar 0", "seed 7"
};

std::vector<ScoredView> chosen_views(const LoadedDenoiser& denoiser, const InferOptions& o) {
  if (o.camera_seed >= 0)
    return {{denoiser.scene().views("test_similar", 1, uint64_t(o.camera_seed))[0], uint64_t(o.camera_seed),
             "seed " + std::to_string(o.camera_seed)}};
  const std::string group = o.test_set.empty() ? "similar" : o.test_set;
  const std::vector<CameraSample> all = test_views(denoiser.scene(), denoiser.config(), group);
  const int available = int(all.size()) - o.index;
  const int count = o.images > 0 ? o.images : available;
  if (available < 1 || count > available)
    throw std::runtime_error("the " + group + " test set of " + o.model + " has " + std::to_string(all.size()) +
                             " images; --index " + std::to_string(o.index) + " --images " + std::to_string(count) +
                             " asks for more");
  std::vector<ScoredView> views;
  for (int i = o.index; i < o.index + count; ++i)
    views.push_back({all[size_t(i)], test_view_id(group, i), group + " " + std::to_string(i)});
  return views;
}

// The view's target (the task's, from its test reference) as a (1, 3, H, W) tensor.
Tensor reference_tensor(const LoadedDenoiser& denoiser, const ScoredView& v, const InferOptions& o, uint64_t input_seed) {
  const ReferenceKey key = test_reference_key(denoiser, v.view, v.id);
  std::vector<float> colour;
  if (!o.ref_cache.empty()) {
    colour = ReferenceCache(o.ref_cache).get(key, denoiser.scene().reference_renderer(), o.threads);
  } else {
    colour = ReferenceCache::render(key, denoiser.scene().reference_renderer(), o.threads).color;
    for (float& c : colour) c = std::isnan(c) ? 0.0f : std::clamp(c, 0.0f, 1.0f);  // as the cache stores it
  }
  colour = denoiser.target(std::move(colour), denoiser.condition(v.view, input_seed));
  Tensor t = Tensor::uninitialized(1, 3, key.height, key.width);
  std::copy(colour.begin(), colour.end(), t.data());
  return t;
}

}  // namespace

int run_importance(const InferOptions& o) {
  refuse_before_work(o);
  const LoadedDenoiser denoiser(o.model, o.shader, o.threads);
  if (denoiser.config().features != FeatureSet::Trace)
    throw std::runtime_error(o.model + ": a model with " + feature_set_name(denoiser.config().features) +
                             " features has no trace channels to score; --importance needs a model trained with "
                             "--features trace");
  if (denoiser.temporal())
    throw std::runtime_error(o.model + ": a temporal model; --importance scores the trace channels of a per-frame "
                             "model (the previous frames it also reads are not trace channels)");
  const std::vector<ScoredView> views = chosen_views(denoiser, o);
  const FeatureLayout& layout = denoiser.shape().layout;
  TaylorImportance importance;
  using Clock = std::chrono::steady_clock;
  for (size_t k = 0; k < views.size(); ++k) {
    const auto t0 = Clock::now();
    const ScoredView& v = views[k];
    progress(&std::cerr, "importance: image " + std::to_string(k + 1) + "/" + std::to_string(views.size()) + " (" +
                             v.name + "): reference", false);
    const uint64_t input_seed = derive_seed(denoiser.config().data_seed, "test-input", v.id);
    const Tensor target = reference_tensor(denoiser, v, o, input_seed);
    progress(&std::cerr, "importance: image " + std::to_string(k + 1) + "/" + std::to_string(views.size()) + " (" +
                             v.name + "): input and gradient", false);
    const Tensor z = denoiser.whitened_input(v.view, input_seed);
    const ImageImportance image = image_importance(denoiser.network(), z, target);
    importance.add(image);
    char done[160];
    std::snprintf(done, sizeof done, "importance: image %zu/%zu (%s): L2 %.6g, %.1f s", k + 1, views.size(),
                  v.name.c_str(), image.loss, std::chrono::duration<double>(Clock::now() - t0).count());
    progress(&std::cerr, done, true);
  }

  const DenoiseScene& scene = denoiser.scene();
  const std::vector<ScoredChannel> channels = scored_channels(scene, layout, importance.theta());
  std::string view_names;
  for (const ScoredView& v : views) view_names += (view_names.empty() ? "" : ", ") + v.name;
  const std::vector<std::string> about = {
      "model " + o.model + " (" + std::to_string(layout.size()) + " input channels), shader " + scene.shader_path,
      std::to_string(views.size()) + " test image(s): " + view_names};
  const std::string text = format_importance_file(scene, channels, about);
  const std::string title = std::filesystem::path(scene.shader_path).filename().string() + ": the top " +
                            std::to_string(std::min(layout.size(), o.importance_top)) + " of " +
                            std::to_string(layout.size()) + " input channels by importance ([index] source variable)";
  const PlotImage chart = plot_importance(channels, o.importance_top, title);

  std::printf("top channels of %s (index in the trace before subsampling, score, source):\n", o.model.c_str());
  for (size_t i = 0; i < channels.size() && i < 10; ++i) {
    const ScoredChannel& c = channels[i];
    std::printf("  %2zu  %6s  %.4g  %s\n", i + 1, c.trace_index >= 0 ? std::to_string(c.trace_index).c_str() : "-",
                c.score, c.label().c_str());
  }
  // The outputs, last: a failure above leaves none of them.
  save_plot(plot_path(o), chart);
  write_file_atomic(o.importance, text);
  std::printf("  importance file: %s\n  chart: %s\n", o.importance.c_str(), plot_path(o).c_str());
  return 0;
}

}  // namespace st
