#include "apps/lib/sim/fluid_model.h"

#include <algorithm>
#include <stdexcept>

#include <tbb/parallel_for.h>

#include "apps/lib/hashing.h"
#include "apps/lib/load_shader.h"

namespace st {

namespace {

constexpr int kStateInputs = 2 * (kFluidStateChannels + kFluidDyeChannels);  // output, then input state
constexpr int kMargin = DenoiseNet::kReceptiveRadius;

}  // namespace

FluidModel::FluidModel(const FluidConfig& config, int threads) : config_(config) {
  if (config.features != "trace" && config.features != "io")
    throw std::invalid_argument("fluid features are trace or io, not '" + config.features + "'");
  if (config.grid < 4 || config.substeps < 1) throw std::invalid_argument("fluid: grid >= 4 and substeps >= 1");
  TracePipelineOptions trace;
  trace.strategy = "full";
  LoadedShader shader = load_shader(config.program, trace);
  simulator_ = std::make_unique<Simulator>(shader.program, config.grid, threads);
  if (!simulator_->has_second_output())
    throw std::runtime_error(config.program + ": a fluid program writes the next dye to a second output");
  // The program's bytes key the model: its data are the program's output, so any edit (a
  // comment too) asks for a new model rather than risk one trained on another fluid.
  trace_hash_ = Fnv1a().add_file(config.program).add(std::to_string(simulator_->trace_length())).hex();
  const int full = int(simulator_->trace_length()) + kStateInputs;
  trace_channels_ = config.features == "trace" ? int(simulator_->trace_length()) : 0;
  input_channels_ = trace_channels_ + kStateInputs;
  DenoiseNetConfig net;
  net.input_channels = input_channels_;
  net.first_width = config.features == "trace" ? config.first_width : width_for_baseline(full, kStateInputs);
  net.output_channels = fluid_output_channels(config);
  net.padding = Padding::Valid;
  net.init = InitScheme::Xavier;
  net.seed = config.seed;
  net_ = std::make_unique<DenoiseNet>(net);
  // The last layer starts at zero: an untrained model predicts the base.
  std::vector<Parameter*> parameters = net_->parameters();
  for (size_t i = parameters.size() - 2; i < parameters.size(); ++i) parameters[i]->value.fill(0.0f);
}

std::string FluidModel::whitening_tag() const {
  return "fluid " + config_.features + " " + std::to_string(input_channels_) + " channels, program " + trace_hash_;
}

void FluidModel::raw_features(const FluidSequences& data, const FluidSample& sample, FluidFrame& coarse,
                              std::vector<float>& trace, std::vector<float>& state_planes,
                              std::vector<const float*>& sources) const {
  const FluidFrame& start = data.frame(sample.sequence, sample.frame);
  coarse = fluid_step(*simulator_, start, data.time(sample.sequence, sample.frame), config_.substeps,
                      trace_channels_ > 0 ? &trace : nullptr);
  const size_t cells = size_t(config_.grid) * config_.grid;
  state_planes.resize(size_t(kStateInputs) * cells);
  const FluidFrame* frames[2] = {&coarse, &start};
  for (int f = 0; f < 2; ++f) {
    float* out = state_planes.data() + size_t(f) * (kStateInputs / 2) * cells;
    for (size_t cell = 0; cell < cells; ++cell) {
      for (int j = 0; j < kFluidStateChannels; ++j) out[size_t(j) * cells + cell] = frames[f]->fluid[cell * 4 + j];
      for (int j = 0; j < kFluidDyeChannels; ++j)
        out[size_t(kFluidStateChannels + j) * cells + cell] = frames[f]->dye[cell * 4 + j];
    }
  }
  sources.clear();
  for (int c = 0; c < trace_channels_; ++c) sources.push_back(trace.data() + size_t(c) * cells);
  for (int j = 0; j < kStateInputs; ++j) sources.push_back(state_planes.data() + size_t(j) * cells);
}

WhiteningStats FluidModel::compute_whitening(const FluidSequences& train, std::mt19937_64& rng) const {
  WhiteningAccumulator accumulator(size_t(input_channels_), released_whitening_options());
  FluidFrame coarse;
  std::vector<float> trace, state_planes;
  std::vector<const float*> sources;
  for (int i = 0; i < config_.whitening_samples; ++i) {
    raw_features(train, draw_fluid_sample(train, config_.substeps, rng), coarse, trace, state_planes, sources);
    accumulator.add(sources, size_t(config_.grid) * config_.grid);
  }
  WhiteningStats stats = accumulator.finish();
  stats.tag = whitening_tag();
  return stats;
}

void FluidModel::set_whitening(WhiteningStats stats) {
  stats.require_compatible(size_t(input_channels_), whitening_tag(), "fluid whitening");
  whitening_ = std::move(stats);
}

float FluidModel::normalise_state(int j, float x) const {
  const ChannelWhitening& w = whitening_.channels[size_t(trace_channels_ + j)];
  return w.scale * x + w.bias;
}

float FluidModel::denormalise_state(int j, float z) const {
  const ChannelWhitening& w = whitening_.channels[size_t(trace_channels_ + j)];
  return (z - w.bias) / w.scale;
}

FluidModel::Step FluidModel::coarse_step(const FluidSequences& data, const std::vector<FluidSample>& samples) const {
  if (whitening_.size() != size_t(input_channels_)) throw std::logic_error("FluidModel: whitening not set");
  const int n = config_.grid, padded = n + 2 * kMargin, batch = int(samples.size());
  const int channels = input_channels_, outputs = fluid_output_channels(config_);
  const size_t cells = size_t(n) * n;
  Step step;
  step.input = Tensor::uninitialized(batch, channels, padded, padded);
  step.base = Tensor::uninitialized(batch, outputs, n, n);
  FluidFrame coarse;
  std::vector<float> trace, state_planes;
  std::vector<const float*> sources;
  for (int b = 0; b < batch; ++b) {
    raw_features(data, samples[size_t(b)], coarse, trace, state_planes, sources);
    float* input = step.input.data() + size_t(b) * channels * padded * padded;
    tbb::parallel_for(0, channels, [&](int c) {
      const float* src = sources[size_t(c)];
      float* dst = input + size_t(c) * padded * padded;
      auto wrap = [n](int i) { return (i % n + n) % n; };  // the margin may be wider than the grid
      for (int r = 0; r < padded; ++r) {
        const int y = wrap(r - kMargin);
        for (int col = 0; col < padded; ++col)
          dst[size_t(r) * padded + col] = whitening_.apply(size_t(c), src[size_t(y) * n + wrap(col - kMargin)]);
      }
    });
    // The base: dye blended from the start (input planes 11..13) to the coarse step's (4..6),
    // then the coarse state (0..3) normalised.
    float* base = step.base.data() + size_t(b) * outputs * cells;
    const float* coarse_dye = state_planes.data() + size_t(kFluidStateChannels) * cells;
    const float* start_dye = state_planes.data() + size_t(kStateInputs / 2 + kFluidStateChannels) * cells;
    for (int k = 0; k < config_.substeps; ++k) {
      const float t = float(k + 1) / float(config_.substeps);
      for (int j = 0; j < kFluidDyeChannels; ++j) {
        float* plane = base + size_t(k * kFluidDyeChannels + j) * cells;
        for (size_t cell = 0; cell < cells; ++cell)
          plane[cell] = start_dye[size_t(j) * cells + cell] +
                        t * (coarse_dye[size_t(j) * cells + cell] - start_dye[size_t(j) * cells + cell]);
      }
    }
    for (int j = 0; j < kFluidStateChannels; ++j) {
      float* plane = base + size_t(config_.substeps * kFluidDyeChannels + j) * cells;
      for (size_t cell = 0; cell < cells; ++cell) plane[cell] = normalise_state(j, state_planes[size_t(j) * cells + cell]);
    }
  }
  return step;
}

Tensor FluidModel::target(const FluidSequences& data, const std::vector<FluidSample>& samples) const {
  const int n = config_.grid, batch = int(samples.size()), outputs = fluid_output_channels(config_);
  const size_t cells = size_t(n) * n;
  Tensor t(batch, outputs, n, n);
  for (int b = 0; b < batch; ++b) {
    const FluidSample& s = samples[size_t(b)];
    if (s.frame + config_.substeps >= data.frames) throw std::invalid_argument("fluid: a sample's targets run past its sequence");
    float* out = t.data() + size_t(b) * outputs * cells;
    for (int k = 0; k < config_.substeps; ++k) {
      const FluidFrame& f = data.frame(s.sequence, s.frame + k + 1);
      for (int j = 0; j < kFluidDyeChannels; ++j)
        for (size_t cell = 0; cell < cells; ++cell) out[size_t(k * kFluidDyeChannels + j) * cells + cell] = f.dye[cell * 4 + j];
    }
    const FluidFrame& end = data.frame(s.sequence, s.frame + config_.substeps);
    for (int j = 0; j < kFluidStateChannels; ++j)
      for (size_t cell = 0; cell < cells; ++cell)
        out[size_t(config_.substeps * kFluidDyeChannels + j) * cells + cell] = normalise_state(j, end.fluid[cell * 4 + j]);
  }
  return t;
}

Tensor FluidModel::predict(const Step& step) {
  Tensor out = net_->infer(step.input);
  for (size_t i = 0; i < out.size(); ++i) out.data()[i] += step.base.data()[i];
  return out;
}

FluidLoss fluid_loss(const Tensor& prediction, const Tensor& target, int substeps, double dye_weight) {
  if (!prediction.same_shape(target)) throw std::invalid_argument("fluid_loss: shapes differ");
  const int dye_channels = substeps * kFluidDyeChannels;
  if (prediction.c() != dye_channels + kFluidStateChannels) throw std::invalid_argument("fluid_loss: channel count");
  FluidLoss loss;
  loss.grad = Tensor::uninitialized(prediction.n(), prediction.c(), prediction.h(), prediction.w());
  const size_t plane = size_t(prediction.h()) * prediction.w();
  const double dye_mean = 1.0 / (double(dye_channels) * prediction.n() * plane);
  const double state_weight = 1.0 / (double(kFluidStateChannels) * prediction.n() * plane);
  for (int b = 0; b < prediction.n(); ++b)
    for (int c = 0; c < prediction.c(); ++c) {
      const bool dye = c < dye_channels;
      const double weight = dye ? dye_mean : state_weight;
      const size_t at = (size_t(b) * prediction.c() + c) * plane;
      double sum = 0;
      for (size_t i = at; i < at + plane; ++i) {
        const double d = double(prediction.data()[i]) - target.data()[i];
        sum += d * d;
        loss.grad.data()[i] = float(2.0 * weight * (dye ? dye_weight : 1.0) * d);
      }
      (dye ? loss.dye : loss.state) += weight * sum;
    }
  loss.value = dye_weight * loss.dye + loss.state;
  return loss;
}

}  // namespace st
