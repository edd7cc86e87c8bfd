// A boids model (paper §5.4, Appendix E): the network that corrects a coarse simulation step,
// with what it reads. Per boid the input is, for ours, the coarse step's program trace (less
// the channels that only say where the flock sits in the batch, runtime/simulation.h) followed
// by the coarse step's output state and its input state (the released feature list appends
// them, docs/REPRODUCTION.md §6); for the I/O baseline only those 8. Inputs are whitened as
// the image models' are (runtime/whitening.h, the released variant); targets are normalised by
// the output-state channels' scale and bias, and the network predicts a correction of the
// normalised coarse output (nn/boids_net.h).
#pragma once

#include <memory>
#include <random>
#include <string>
#include <vector>

#include "apps/lib/sim/boids_config.h"
#include "apps/lib/sim/boids_data.h"
#include "nn/boids_net.h"
#include "nn/tensor.h"
#include "runtime/simulation.h"
#include "runtime/whitening.h"

namespace st {

class BoidsModel {
 public:
  // Compiles the config's program (with its full trace for ours) and builds the network.
  // Throws ShaderError / std::runtime_error for a program that does not compile or is no
  // simulation program.
  BoidsModel(const BoidsConfig& config, int threads = 0);

  const BoidsConfig& config() const { return config_; }
  const Simulator& simulator() const { return *simulator_; }
  BoidsNet& net() { return *net_; }
  int input_channels() const { return input_channels_; }
  // Whitening statistics tag: the features and the trace the channels come from.
  std::string whitening_tag() const;

  // Statistics of the raw input channels over `samples` random training examples.
  WhiteningStats compute_whitening(const BoidsTrajectories& train, std::mt19937_64& rng) const;
  void set_whitening(WhiteningStats stats);  // throws std::runtime_error for another channel count or tag
  const WhiteningStats& whitening() const { return whitening_; }

  // The coarse step of every flock of `states` (flocks x boids x 4) by its multiplier, and
  // the network input made of it: input (flocks, channels, 1, boids), whitened.
  struct Step {
    Tensor input;
    std::vector<float> coarse;  // the coarse step's states, world units
  };
  Step coarse_step(const std::vector<float>& states, const std::vector<int>& m) const;
  // World-unit states (flocks x boids x 4) in the normalised space the network predicts in.
  Tensor normalise(const std::vector<float>& states, int flocks) const;
  std::vector<float> denormalise(const Tensor& prediction) const;
  // The corrected step: coarse step, network, back to world units.
  std::vector<float> predict(const std::vector<float>& states, const std::vector<int>& m);

 private:
  // The coarse step with its trace; `sources` gets one pointer per input channel into
  // `trace` and `states_planes` (lanes flock-major).
  void raw_features(const std::vector<float>& states, const std::vector<int>& m, std::vector<float>& coarse,
                    std::vector<float>& trace, std::vector<float>& state_planes,
                    std::vector<const float*>& sources) const;

  BoidsConfig config_;
  std::unique_ptr<Simulator> simulator_;
  std::vector<size_t> kept_trace_channels_;
  std::string trace_hash_;
  int input_channels_ = 0;
  int next_state_channel_ = 0;  // first of the 4 coarse-output channels
  WhiteningStats whitening_;
  std::unique_ptr<BoidsNet> net_;
};

}  // namespace st
