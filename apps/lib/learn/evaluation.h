// Inference of a trained denoiser on a full image and its evaluation (paper §5.1, Table 3):
// the 1-spp trace render with the 16-pixel margin, whitening, the network (valid
// convolutions), the timing of each, and with a reference the errors of ours, of the 1-spp
// input and of equal-time supersampling (as many samples per pixel as fit in the time ours
// took, averaged, sigma = the reference sigma).
#pragma once

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "apps/lib/learn/denoise_config.h"
#include "apps/lib/learn/denoise_model.h"
#include "apps/lib/learn/reference_cache.h"
#include "apps/lib/learn/shader_setup.h"
#include "apps/lib/learn/task.h"
#include "apps/lib/learn/temporal.h"
#include "nn/banded_inference.h"
#include "nn/bf16_net.h"
#include "nn/model.h"
#include "runtime/whitening.h"

namespace st {

struct ImageErrors {
  double psnr = 0, ssim = 0, flip = 0, mse = 0;
};
// On 8-bit quantised images, as the paper evaluates its PNGs; SSIM with data_range 1.
ImageErrors image_errors(const std::vector<float>& reference, const std::vector<float>& test, int width, int height);

// MSE as image_errors computes it (8-bit images), apart over the pixels whose ray hits the
// geometry and those whose ray misses it (`hits`: Renderer::pixel_hits of the window). A
// part without pixels is NaN.
struct HitSplitErrors {
  double hit_fraction = 0, mse_hit = 0, mse_miss = 0;
};
HitSplitErrors hit_split_errors(const std::vector<float>& reference, const std::vector<float>& test,
                                const std::vector<float>& hits, int width, int height);

// The centred square of side config.test_window (clipped to the image), or the whole image
// when it is 0. The camera and fragCoord stay those of the whole image.
ImageWindow evaluation_window(const DenoiseScene& scene, const DenoiseConfig& config);

// How many whitened input values lie beyond the clamping range measured on the training data
// (|z| > 1), over the trace channels and over the colour and aux channels that are not in the
// trace (the jitter and a task's conditions are not counted). A test view unlike the training
// views shows here: such values are clamped at ±2 or extrapolated by a network that never saw
// them. Channels with long tails are clipped on training data too, so compare views.
struct InputsOutsideRange {
  size_t trace = 0, trace_values = 0, features = 0, feature_values = 0;
  // NaN where nothing of that kind was counted.
  double trace_fraction() const { return trace_values ? double(trace) / double(trace_values) : std::nan(""); }
  double feature_fraction() const { return feature_values ? double(features) / double(feature_values) : std::nan(""); }
  double fraction() const {  // over every counted input
    const size_t values = trace_values + feature_values;
    return values ? double(trace + features) / double(values) : std::nan("");
  }
};
// Adds the values of `input` (one image, whitened, channels as `layout`) to `counts`.
void count_inputs_outside_range(const Tensor& input, const FeatureLayout& layout, InputsOutsideRange& counts);

class LoadedDenoiser {
 public:
  // Reads DIR/config.json, builds the scene (shader_override, if not empty, must have the
  // scene hash the model was trained on), the network from best.ckpt (last.ckpt when no
  // best) and the whitening statistics. Throws std::runtime_error naming what is wrong.
  // `precision`: the network's arithmetic in denoise() (nn/bf16_net.h; Auto: bf16 where the
  // CPU has it); an unavailable Bf16 throws std::invalid_argument saying why.
  LoadedDenoiser(const std::string& model_dir, const std::string& shader_override, int threads,
                 Precision precision = Precision::Fp32);

  const DenoiseConfig& config() const { return config_; }
  const DenoiseScene& scene() const { return scene_; }
  const ImageWindow& window() const { return window_; }
  const ModelShape& shape() const { return shape_; }
  // Fp32 or Bf16: what the constructor's precision resolved to.
  Precision precision() const { return bf16_ ? Precision::Bf16 : Precision::Fp32; }
  // denoise() renders and feeds the network band by band of rows (nn/banded_inference.h: the
  // same output); false: the whole input at once (tests and bench_infer_process compare them).
  void set_banded(bool banded) { banded_ = banded; }
  // The network, for a caller that runs its own forward and backward (feature importance).
  DenoiseNet& network() const { return *net_; }

  const Task& task() const { return *task_; }
  // The task's condition of `view` over window() with the margin (task.h), keyed by the
  // input's seed: equal for every model of a shader given the same view and seed.
  TaskCondition condition(const CameraSample& view, uint64_t seed) const;
  // The network's input for `view`: the 1-spp render of window() with the margin and the
  // task's condition planes, whitened, shape (1, N, H + 2 margin, W + 2 margin).
  Tensor whitened_input(const CameraSample& view, uint64_t seed) const;
  // What the output of `view` is scored against: its reference over window() made into the
  // task's target with the condition denoise() used (the reference itself for denoise).
  std::vector<float> target(std::vector<float> reference, const TaskCondition& condition) const;

  struct Result {
    std::vector<float> input_colour, output;  // 3 planes each over window(), output clipped to [0, 1]
    SeenFrame seen;                           // the frame as a temporal model's next frame sees it
    TaskCondition condition;                  // over window() with the margin
    double render_seconds = 0, whiten_seconds = 0, network_seconds = 0;  // render: input and condition
    double total_seconds() const { return render_seconds + whiten_seconds + network_seconds; }
    InputsOutsideRange outside;
  };
  // A temporal model (config().temporal_frames > 0) also takes the two frames before this one
  // (temporal.h), older first; others take none. Throws std::invalid_argument otherwise.
  Result denoise(const CameraSample& view, uint64_t seed, const SeenFrame* older = nullptr,
                 const SeenFrame* newer = nullptr) const;
  bool temporal() const { return config_.temporal_frames > 0; }
  // One of the two frames a temporal sequence starts from: its input rendered for its colour,
  // its output the target made of `reference` (over window()). No network runs.
  Result given(const CameraSample& view, uint64_t seed, std::vector<float> reference) const;

 private:
  DenoiseConfig config_;
  const Task* task_ = nullptr;
  DenoiseScene scene_;
  ImageWindow window_;
  ModelShape shape_;
  WhiteningStats stats_;
  std::unique_ptr<DenoiseNet> net_;
  std::unique_ptr<Bf16DenoiseNet> bf16_;  // the network in bf16, when that is the precision
  bool banded_ = true;
  int threads_;

  // The 1-spp render of window() with the margin the valid convolutions eat.
  RenderRequest input_request(const CameraSample& view, uint64_t seed) const;
  // Renders `view` with its trace channels whitened straight into `input` as the executor
  // stores them (RenderRequest::trace_destinations), and returns the frame (without trace)
  // whose other planes still have to be whitened into it; `input` is (1, N, H, W) of the
  // request's window.
  Frame render_into_input(const CameraSample& view, uint64_t seed, Tensor& input) const;
  // Whitens the channels of `frame` that render_into_input left (jitter, colour, aux,
  // condition) into `input`.
  void whiten_the_rest(const Frame& frame, Tensor& input) const;
  // denoise()'s input and network, band by band of rows (set_banded) or the whole input at
  // once: returns the network's output; adds the times, the condition and the seen colour to
  // `result`, and sets `colour` to the input's 1-spp colour (3 planes, with the margin).
  Tensor network_by_bands(const CameraSample& view, uint64_t seed, const RenderRequest& r, const Tensor* late,
                          Result& result, std::vector<float>& colour) const;
  Tensor network_whole(const CameraSample& view, uint64_t seed, const RenderRequest& r, const Tensor* late,
                       Result& result, std::vector<float>& colour) const;
};

// The test views of `group` (similar | closer | farther) with the config's counts.
std::vector<CameraSample> test_views(const DenoiseScene& scene, const DenoiseConfig& config, const std::string& group);

// The number of image `index` of test group `group` in the seeds of its 1-spp input
// ("test-input") and its reference ("test-reference"): distinct across the groups.
uint64_t test_view_id(const std::string& group, int index);

// The cache key of the test reference of `view` (number `view_id`) over the model's
// evaluation window, at the model's test sample count (or the settings' reference count).
ReferenceKey test_reference_key(const LoadedDenoiser& denoiser, const CameraSample& view, uint64_t view_id);

struct SupersamplingResult {
  int spp = 1;
  double seconds = 0, one_sample_seconds = 0;
  std::vector<float> colour;
};
// Equal-time supersampling of `window`: times a colour-only 1-spp render, then renders
// max(1, floor(budget / that)) samples per pixel.
SupersamplingResult equal_time_supersampling(const DenoiseScene& scene, const CameraSample& view,
                                             const ImageWindow& window, double budget_seconds, uint64_t seed,
                                             int threads);

}  // namespace st
