#include "apps/lib/learn/evaluation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "apps/lib/atomic_file.h"
#include "apps/lib/image/flip.h"
#include "apps/lib/image/metrics.h"
#include "apps/lib/learn/dataset.h"
#include "apps/lib/learn/model_dir.h"
#include "nn/checkpoint.h"
#include "nn/parallel.h"

namespace st {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

}  // namespace

void count_inputs_outside_range(const Tensor& input, const FeatureLayout& layout, InputsOutsideRange& counts) {
  const size_t pixels = size_t(input.h()) * size_t(input.w());
  for (int c = 0; c < layout.size(); ++c) {
    const FeatureSource::Kind kind = layout.channels[size_t(c)].kind;
    if (kind == FeatureSource::Kind::Jitter ||
        std::find(layout.condition_inputs.begin(), layout.condition_inputs.end(), c) != layout.condition_inputs.end())
      continue;
    const float* plane = input.plane(0, c);
    size_t outside = 0;
    for (size_t i = 0; i < pixels; ++i) outside += std::fabs(plane[i]) > 1.0f;
    if (kind == FeatureSource::Kind::Trace) {
      counts.trace += outside;
      counts.trace_values += pixels;
    } else {
      counts.features += outside;
      counts.feature_values += pixels;
    }
  }
}

ImageWindow evaluation_window(const DenoiseScene& scene, const DenoiseConfig& config) {
  if (config.test_window <= 0) return {0, 0, scene.settings.image_width, scene.settings.image_height};
  const int w = std::min(config.test_window, scene.settings.image_width), h = std::min(config.test_window, scene.settings.image_height);
  return {(scene.settings.image_width - w) / 2, (scene.settings.image_height - h) / 2, w, h};
}

ImageErrors image_errors(const std::vector<float>& reference, const std::vector<float>& test, int width, int height) {
  const std::vector<float> r8 = quantize_8bit(reference), t8 = quantize_8bit(test);
  const RgbView r{r8, width, height}, t{t8, width, height};
  return {psnr(r, t), ssim(r, t), flip_ldr(r, t).mean, mean_squared_error(r, t)};
}

HitSplitErrors hit_split_errors(const std::vector<float>& reference, const std::vector<float>& test,
                                const std::vector<float>& hits, int width, int height) {
  const size_t n = size_t(width) * height;
  if (reference.size() != 3 * n || test.size() != 3 * n || hits.size() != n)
    throw std::invalid_argument("hit_split_errors: images and hit mask of different sizes");
  const std::vector<float> r8 = quantize_8bit(reference), t8 = quantize_8bit(test);
  double sum[2] = {0, 0};
  size_t count[2] = {0, 0};
  for (size_t i = 0; i < n; ++i) {
    const int hit = hits[i] > 0.5f ? 1 : 0;
    for (size_t c = 0; c < 3; ++c) {
      const double d = double(r8[c * n + i]) - t8[c * n + i];
      sum[hit] += d * d;
    }
    ++count[hit];
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto mean = [&](int k) { return count[k] ? sum[k] / (3.0 * double(count[k])) : nan; };
  return {double(count[1]) / double(n), mean(1), mean(0)};
}

LoadedDenoiser::LoadedDenoiser(const std::string& model_dir, const std::string& shader_override, int threads,
                               Precision precision)
    : threads_(threads) {
  const ModelDir dir{model_dir};
  const std::string config_path = dir.config();
  if (!std::filesystem::exists(config_path))
    throw std::runtime_error(model_dir + ": not a model directory (no config.json; run train first)");
  nlohmann::json stored;
  try {
    stored = nlohmann::json::parse(read_file(config_path));
    config_ = denoise_config_from_json(stored.at("config"));
  } catch (const std::exception& e) {
    throw std::runtime_error(config_path + ": not a valid run configuration (" + e.what() + ")");
  }
  task_ = &task_named(config_.task);
  const std::string shader = shader_override.empty() ? config_.shader : shader_override;
  scene_ = load_task_scene(shader, config_.task, config_.trace_choice());
  if (scene_.scene_hash != stored.at("scene_hash").get<std::string>())
    throw std::runtime_error(shader + ": this shader (or its settings or textures) differs from the one the model in " +
                             model_dir + " was trained on (" + config_.shader + ")");
  require_same_trace(stored, scene_, config_, config_path, "train it again");
  window_ = evaluation_window(scene_, config_);
  shape_ = model_shape(scene_, config_);
  const std::string whitening_path = dir.whitening();
  stats_ = WhiteningStats::load(whitening_path);
  stats_.require_compatible(size_t(shape_.layout.size()), whitening_tag(scene_, shape_.layout), whitening_path);
  net_ = std::make_unique<DenoiseNet>(shape_.net);
  const std::string checkpoint = dir.checkpoint_to_run();
  if (checkpoint.empty())
    throw std::runtime_error(model_dir + ": no checkpoint yet (best.ckpt / last.ckpt)");
  require_own_checkpoint(checkpoint, scene_, config_.features);
  load_checkpoint(checkpoint, *net_);
  if (resolve_precision(precision, net_->config()) == Precision::Bf16) bf16_ = std::make_unique<Bf16DenoiseNet>(*net_);
  if (threads > 0) set_nn_threads(threads);
}

RenderRequest LoadedDenoiser::input_request(const CameraSample& view, uint64_t seed) const {
  const int m = config_.margin;
  RenderRequest r = scene_.request(view, threads_, window_);
  r.x0 -= m;
  r.y0 -= m;
  r.width += 2 * m;
  r.height += 2 * m;
  r.sigma = scene_.settings.input_sigma;
  r.seed = seed;
  r.trace = config_.features == FeatureSet::Trace;
  r.jitter_channels = r.trace;
  return r;
}

TaskCondition LoadedDenoiser::condition(const CameraSample& view, uint64_t seed) const {
  RenderRequest r = input_request(view, seed);
  r.seed = derive_seed(seed, "condition");
  return task_condition(*task_, scene_, r);
}

std::vector<float> LoadedDenoiser::target(std::vector<float> reference, const TaskCondition& condition) const {
  return task_target(*task_, std::move(reference), window_.width, window_.height, condition.cropped(config_.margin));
}

Frame LoadedDenoiser::render_into_input(const CameraSample& view, uint64_t seed, Tensor& input) const {
  RenderRequest r = input_request(view, seed);
  if (r.trace) whiten_trace_as_stored(r, scene_.program.trace.size(), shape_.layout, stats_, input, 0);
  return scene_.renderer->render(r);
}

void LoadedDenoiser::whiten_the_rest(const Frame& frame, Tensor& input) const {
  fill_whitened(frame, shape_.layout, stats_, input, 0, /*trace_already_there=*/true);
}

Tensor LoadedDenoiser::whitened_input(const CameraSample& view, uint64_t seed) const {
  const RenderRequest r = input_request(view, seed);
  Tensor input = Tensor::uninitialized(1, shape_.layout.size(), r.height, r.width);  // every value is written
  Frame frame = render_into_input(view, seed, input);
  append_condition_planes(*task_, condition(view, seed), frame);
  whiten_the_rest(frame, input);
  return input;
}

// Band by band (nn/banded_inference.h): each band of rows is rendered, whitened and put
// through the per-pixel front layers at once, so the input of the whole image (hundreds of
// trace channels) is never held, nor its pages touched.
Tensor LoadedDenoiser::network_by_bands(const CameraSample& view, uint64_t seed, const RenderRequest& r,
                                        const Tensor* late_planes_in, Result& result, std::vector<float>& colour) const {
  const int channels = shape_.layout.size();
  const int rows = std::max(8, int((size_t(32) << 20) / (sizeof(float) * size_t(channels) * size_t(r.width))));
  const std::unique_ptr<BandedInference> run = bf16_ ? bf16_->banded(1, r.height, r.width, late_planes_in)
                                                     : banded_inference(*net_, 1, r.height, r.width, late_planes_in);
  result.condition = condition(view, seed);
  Frame conditions;  // the task's condition planes over the whole window, sliced per band
  conditions.width = r.width;
  conditions.height = r.height;
  append_condition_planes(*task_, result.condition, conditions);
  result.seen.colour = Tensor::uninitialized(1, int(shape_.layout.colour_inputs.size()), r.height, r.width);
  colour.resize(size_t(3) * r.width * r.height);
  Tensor band;
  for (int y0 = 0; y0 < r.height; y0 += rows) {
    const int h = std::min(rows, r.height - y0);
    if (band.h() != h) band = Tensor::uninitialized(1, channels, h, r.width);  // every value is written
    RenderRequest rb = r;
    rb.y0 = r.y0 + y0;
    rb.height = h;
    auto t0 = Clock::now();
    if (rb.trace) whiten_trace_as_stored(rb, scene_.program.trace.size(), shape_.layout, stats_, band, 0);
    Frame frame = scene_.renderer->render(rb);
    result.render_seconds += seconds_since(t0);
    const size_t offset = size_t(y0) * r.width, pixels = size_t(h) * r.width;
    for (size_t k = 0; k < conditions.aux_names.size(); ++k) {
      const float* plane = conditions.plane(conditions.aux, k) + offset;
      frame.aux.insert(frame.aux.end(), plane, plane + pixels);
      frame.aux_names.push_back(conditions.aux_names[k]);
    }
    t0 = Clock::now();
    whiten_the_rest(frame, band);
    result.whiten_seconds += seconds_since(t0);
    count_inputs_outside_range(band, shape_.layout, result.outside);  // a diagnostic, not timed
    for (int c = 0; c < 3; ++c)
      std::copy_n(frame.color.data() + c * pixels, pixels, colour.data() + c * size_t(r.width) * r.height + offset);
    for (size_t k = 0; k < shape_.layout.colour_inputs.size(); ++k)
      std::copy_n(band.plane(0, shape_.layout.colour_inputs[k]), pixels, result.seen.colour.plane(0, int(k)) + offset);
    t0 = Clock::now();
    run->add_rows(band, y0);
    result.network_seconds += seconds_since(t0);
  }
  const auto t0 = Clock::now();
  Tensor out = run->finish();
  result.network_seconds += seconds_since(t0);
  return out;
}

Tensor LoadedDenoiser::network_whole(const CameraSample& view, uint64_t seed, const RenderRequest& r,
                                     const Tensor* late_planes_in, Result& result, std::vector<float>& colour) const {
  Tensor input = Tensor::uninitialized(1, shape_.layout.size(), r.height, r.width);  // every value is written
  auto t0 = Clock::now();
  Frame frame = render_into_input(view, seed, input);  // the trace whitened as it is stored
  result.condition = condition(view, seed);
  append_condition_planes(*task_, result.condition, frame);
  result.render_seconds = seconds_since(t0);

  t0 = Clock::now();
  whiten_the_rest(frame, input);
  result.whiten_seconds = seconds_since(t0);
  count_inputs_outside_range(input, shape_.layout, result.outside);  // a diagnostic, not timed

  t0 = Clock::now();
  Tensor out = bf16_ ? bf16_->infer(input, late_planes_in) : net_->infer(input, late_planes_in);
  result.network_seconds = seconds_since(t0);
  colour = std::move(frame.color);
  result.seen.colour = channels_of(input, shape_.layout.colour_inputs);
  return out;
}

LoadedDenoiser::Result LoadedDenoiser::denoise(const CameraSample& view, uint64_t seed, const SeenFrame* older,
                                               const SeenFrame* newer) const {
  if (temporal() != (older && newer))
    throw std::invalid_argument(temporal() ? "a temporal model denoises a frame from the two before it"
                                           : "a per-frame model takes no previous frames");
  Result result;
  const int W = window_.width, H = window_.height, m = config_.margin;
  const RenderRequest r = input_request(view, seed);
  Tensor late;
  if (temporal()) late = late_planes(*older, *newer, m);
  const Tensor* late_planes_in = temporal() ? &late : nullptr;
  std::vector<float> colour;  // the input's 1-spp colour, 3 planes of r.width x r.height
  const Tensor out = banded_ ? network_by_bands(view, seed, r, late_planes_in, result, colour)
                             : network_whole(view, seed, r, late_planes_in, result, colour);

  result.output.resize(size_t(3) * W * H);
  result.input_colour.resize(result.output.size());
  for (int c = 0; c < 3; ++c)
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const size_t i = size_t(c) * W * H + size_t(y) * W + x;
        const float v = out.at(0, c, y, x);
        result.output[i] = std::isnan(v) ? 0.0f : std::clamp(v, 0.0f, 1.0f);
        result.input_colour[i] = colour[size_t(c) * r.width * r.height + size_t(y + m) * r.width + x + m];
      }
  result.seen.output = Tensor::uninitialized(1, 3, H, W);
  std::copy(result.output.begin(), result.output.end(), result.seen.output.data());
  return result;
}

LoadedDenoiser::Result LoadedDenoiser::given(const CameraSample& view, uint64_t seed,
                                              std::vector<float> reference) const {
  Result result;
  const int W = window_.width, H = window_.height, m = config_.margin;
  result.condition = condition(view, seed);
  result.output = target(std::move(reference), result.condition);
  const Tensor input = whitened_input(view, seed);
  result.seen.colour = channels_of(input, shape_.layout.colour_inputs);
  result.seen.output = Tensor::uninitialized(1, 3, H, W);
  std::copy(result.output.begin(), result.output.end(), result.seen.output.data());
  result.input_colour.resize(result.output.size());
  // The whitened colour is 2c - 1 (fix_colour_channels): the 1-spp colour back from it.
  for (int c = 0; c < 3; ++c)
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
        result.input_colour[size_t(c) * W * H + size_t(y) * W + x] = 0.5f * (result.seen.colour.at(0, c, y + m, x + m) + 1);
  return result;
}

uint64_t test_view_id(const std::string& group, int index) {
  return uint64_t(index) + (group == "similar" ? 0 : group == "closer" ? 1000 : 2000);
}

ReferenceKey test_reference_key(const LoadedDenoiser& denoiser, const CameraSample& view, uint64_t view_id) {
  const DenoiseScene& scene = denoiser.scene();
  const ImageWindow& window = denoiser.window();
  ReferenceKey key;
  key.scene_hash = scene.target_hash;
  key.camera = view.camera;
  key.time = view.time;
  key.image_width = scene.settings.image_width;
  key.image_height = scene.settings.image_height;
  key.x0 = window.x0;
  key.y0 = window.y0;
  key.width = window.width;
  key.height = window.height;
  key.spp = denoiser.config().test_reference_spp > 0 ? denoiser.config().test_reference_spp : scene.settings.reference_spp;
  key.sigma = scene.settings.reference_sigma;
  key.seed = derive_seed(denoiser.config().data_seed, "test-reference", view_id);
  return key;
}

std::vector<CameraSample> test_views(const DenoiseScene& scene, const DenoiseConfig& config, const std::string& group) {
  const int count = group == "similar" ? config.test_similar
                    : group == "closer" ? config.test_closer
                    : group == "farther" ? config.test_farther
                                         : -1;
  if (count < 0) throw std::invalid_argument("unknown test set '" + group + "' (expected similar, closer or farther)");
  return scene.views("test_" + group, count, config.data_seed);
}

SupersamplingResult equal_time_supersampling(const DenoiseScene& scene, const CameraSample& view,
                                             const ImageWindow& window, double budget_seconds, uint64_t seed,
                                             int threads) {
  SupersamplingResult s;
  RenderRequest r = scene.request(view, threads, window);
  r.sigma = scene.settings.reference_sigma;
  r.trace = false;
  r.jitter_channels = false;
  r.seed = seed;
  // The per-sample cost: the median of three 1-spp renders (the first warms caches).
  std::vector<double> times;
  Frame one;
  for (int k = 0; k < 3; ++k) {
    const auto t0 = Clock::now();
    one = scene.renderer->render(r);
    times.push_back(seconds_since(t0));
  }
  std::sort(times.begin(), times.end());
  s.one_sample_seconds = times[1];
  s.spp = std::max(1, int(std::floor(budget_seconds / std::max(s.one_sample_seconds, 1e-9))));
  s.seconds = s.one_sample_seconds;
  s.colour = one.color;
  // Many samples need not cost spp times one (per-call overheads): one correction step
  // from the measured time brings the sample count back to the budget.
  for (int attempt = 0; attempt < 2 && s.spp > 1; ++attempt) {
    r.spp = s.spp;
    const auto t0 = Clock::now();
    s.colour = scene.renderer->render(r).color;
    s.seconds = seconds_since(t0);
    if (s.seconds <= 1.25 * budget_seconds) break;
    s.spp = std::max(1, int(std::floor(s.spp * budget_seconds / s.seconds)));
    if (s.spp == 1) {
      s.colour = one.color;
      s.seconds = s.one_sample_seconds;
    }
  }
  for (float& v : s.colour) v = std::isnan(v) ? 0.0f : std::clamp(v, 0.0f, 1.0f);
  return s;
}

}  // namespace st
