#include "apps/lib/sim/boids_model.h"

#include <algorithm>
#include <stdexcept>

#include <tbb/parallel_for.h>

#include "apps/lib/hashing.h"
#include "apps/lib/load_shader.h"

namespace st {

BoidsModel::BoidsModel(const BoidsConfig& config, int threads) : config_(config) {
  if (config.features != "trace" && config.features != "io")
    throw std::invalid_argument("boids features are trace or io, not '" + config.features + "'");
  TracePipelineOptions trace;
  trace.strategy = "full";
  LoadedShader shader = load_shader(config.program, trace);
  simulator_ = std::make_unique<Simulator>(shader.program, config.boids, threads);
  trace_hash_ = Fnv1a().add_file(config.program).add(std::to_string(simulator_->trace_length())).hex();
  if (config.features == "trace") {
    const std::vector<size_t> rows = simulator_->row_channels();
    for (size_t c = 0; c < simulator_->trace_length(); ++c)
      if (!std::binary_search(rows.begin(), rows.end(), c)) kept_trace_channels_.push_back(c);
  }
  next_state_channel_ = int(kept_trace_channels_.size());
  input_channels_ = next_state_channel_ + 2 * kAgentStateSize;
  BoidsNetConfig net;
  net.input_channels = input_channels_;
  net.first_width = config.features == "trace" ? config.first_width : config.io_first_width;
  net.boids = config.boids;
  net.state = kAgentStateSize;
  for (int j = 0; j < kAgentStateSize; ++j) net.residual_channels.push_back(next_state_channel_ + j);
  net.seed = config.seed;
  net_ = std::make_unique<BoidsNet>(net);
}

std::string BoidsModel::whitening_tag() const {
  return "boids " + config_.features + " " + std::to_string(input_channels_) + " channels, program " + trace_hash_;
}

void BoidsModel::raw_features(const std::vector<float>& states, const std::vector<int>& m, std::vector<float>& coarse,
                              std::vector<float>& trace, std::vector<float>& state_planes,
                              std::vector<const float*>& sources) const {
  std::vector<float> dt(m.size());
  for (size_t f = 0; f < m.size(); ++f) dt[f] = boids_step_length(m[f]);
  const bool ours = !kept_trace_channels_.empty();
  simulator_->step(states, dt, coarse, ours ? &trace : nullptr);
  const size_t lanes = m.size() * size_t(config_.boids);
  state_planes.resize(2 * kAgentStateSize * lanes);
  for (size_t lane = 0; lane < lanes; ++lane)
    for (int j = 0; j < kAgentStateSize; ++j) {
      state_planes[size_t(j) * lanes + lane] = coarse[lane * kAgentStateSize + j];
      state_planes[size_t(kAgentStateSize + j) * lanes + lane] = states[lane * kAgentStateSize + j];
    }
  sources.clear();
  for (size_t c : kept_trace_channels_) sources.push_back(trace.data() + c * lanes);
  for (int j = 0; j < 2 * kAgentStateSize; ++j) sources.push_back(state_planes.data() + size_t(j) * lanes);
}

WhiteningStats BoidsModel::compute_whitening(const BoidsTrajectories& train, std::mt19937_64& rng) const {
  const StepMultipliers multipliers(config_.m_lo, config_.m_hi, config_.m_decay);
  WhiteningAccumulator accumulator(size_t(input_channels_), released_whitening_options());
  const size_t flock_size = train.flock_size();
  std::vector<float> states, targets(flock_size), coarse, trace, state_planes;
  std::vector<const float*> sources;
  for (int done = 0; done < config_.whitening_samples;) {
    const int n = std::min(config_.batch, config_.whitening_samples - done);
    states.resize(size_t(n) * flock_size);
    std::vector<int> m(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) {
      const BoidsSample s = draw_sample(train, multipliers, rng);
      m[size_t(i)] = s.m;
      gather_sample(train, s, random_boid_order(config_.boids, rng), states.data() + size_t(i) * flock_size,
                    targets.data());
    }
    raw_features(states, m, coarse, trace, state_planes, sources);
    accumulator.add(sources, size_t(n) * config_.boids);
    done += n;
  }
  WhiteningStats stats = accumulator.finish();
  stats.tag = whitening_tag();
  return stats;
}

void BoidsModel::set_whitening(WhiteningStats stats) {
  stats.require_compatible(size_t(input_channels_), whitening_tag(), "boids whitening");
  whitening_ = std::move(stats);
}

BoidsModel::Step BoidsModel::coarse_step(const std::vector<float>& states, const std::vector<int>& m) const {
  if (whitening_.size() != size_t(input_channels_)) throw std::logic_error("BoidsModel: whitening not set");
  Step step;
  std::vector<float> trace, state_planes;
  std::vector<const float*> sources;
  raw_features(states, m, step.coarse, trace, state_planes, sources);
  const int flocks = int(m.size()), boids = config_.boids, channels = input_channels_;
  step.input = Tensor::uninitialized(flocks, channels, 1, boids);
  float* out = step.input.data();
  // Whitened and moved from lanes (flock-major) to the network's (flock, channel, boid).
  tbb::parallel_for(0, channels, [&](int c) {
    const float* src = sources[size_t(c)];
    for (int f = 0; f < flocks; ++f)
      for (int b = 0; b < boids; ++b)
        out[(size_t(f) * channels + c) * boids + b] = whitening_.apply(size_t(c), src[size_t(f) * boids + b]);
  });
  return step;
}

Tensor BoidsModel::normalise(const std::vector<float>& states, int flocks) const {
  const int values = config_.boids * kAgentStateSize;
  Tensor t(flocks, values, 1, 1);
  for (int f = 0; f < flocks; ++f)
    for (int v = 0; v < values; ++v) {
      const ChannelWhitening& w = whitening_.channels[size_t(next_state_channel_ + v % kAgentStateSize)];
      t.data()[size_t(f) * values + v] = w.scale * states[size_t(f) * values + v] + w.bias;
    }
  return t;
}

std::vector<float> BoidsModel::denormalise(const Tensor& prediction) const {
  std::vector<float> states(prediction.size());
  for (size_t i = 0; i < states.size(); ++i) {
    const ChannelWhitening& w = whitening_.channels[size_t(next_state_channel_) + i % kAgentStateSize];
    states[i] = (prediction.data()[i] - w.bias) / w.scale;
  }
  return states;
}

std::vector<float> BoidsModel::predict(const std::vector<float>& states, const std::vector<int>& m) {
  const Step step = coarse_step(states, m);
  return denormalise(net_->forward(step.input, false));
}

}  // namespace st
