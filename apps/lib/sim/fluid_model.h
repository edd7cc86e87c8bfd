// A fluid model (paper Appendix I): the Figure-3 network (nn/model.h) with 34 outputs that
// turns one coarse step of shaders/fluid.glsl into the dye of each fine frame it spans and the
// fluid state at its end. Per cell the input is, for ours, the coarse step's program trace
// followed by the step's input and output state (7 + 7: fluid and dye), as the boids models'
// is; for the I/O baseline only those 14 (the paper's "initial and output fluid states").
// Inputs are whitened (runtime/whitening.h, the released variant) and wrapped around the
// periodic grid by the network's receptive radius, so the valid-padding network sees the
// torus. The network predicts a correction of a base that needs no learning: the dye of fine
// frame k blended from the start's dye to the coarse step's by k/substeps, and the coarse
// step's state, normalised by its whitening (the last layer starts at zero, so an untrained
// model is that base).
#pragma once

#include <memory>
#include <random>
#include <string>
#include <vector>

#include "apps/lib/sim/fluid_config.h"
#include "apps/lib/sim/fluid_data.h"
#include "nn/model.h"
#include "nn/tensor.h"
#include "runtime/simulation.h"
#include "runtime/whitening.h"

namespace st {

class FluidModel {
 public:
  // Compiles the config's program (with its full trace) and builds the network. Throws
  // ShaderError / std::runtime_error for a program that does not compile or is no simulation
  // program with a second output.
  FluidModel(const FluidConfig& config, int threads = 0);

  const FluidConfig& config() const { return config_; }
  const Simulator& simulator() const { return *simulator_; }
  DenoiseNet& net() { return *net_; }
  int input_channels() const { return input_channels_; }
  std::string whitening_tag() const;

  // Statistics of the raw input channels over whitening_samples random training examples.
  WhiteningStats compute_whitening(const FluidSequences& train, std::mt19937_64& rng) const;
  void set_whitening(WhiteningStats stats);  // throws std::runtime_error for another channel count or tag

  // The coarse steps of `samples`: the network input (B, channels, grid + 32, grid + 32) and
  // the base its output corrects (B, 34, grid, grid). Rows go up the grid.
  struct Step {
    Tensor input, base;
  };
  Step coarse_step(const FluidSequences& data, const std::vector<FluidSample>& samples) const;
  // What the network should make of the base: the fine frames' dye, then the end's state
  // normalised as the base is (B, 34, grid, grid).
  Tensor target(const FluidSequences& data, const std::vector<FluidSample>& samples) const;
  // base + network.
  Tensor predict(const Step& step);
  // State channel j (0..3) in the space the network predicts in, and back.
  float normalise_state(int j, float x) const;
  float denormalise_state(int j, float z) const;

 private:
  // The coarse step's raw channels of one sample, one plane per input channel.
  void raw_features(const FluidSequences& data, const FluidSample& sample, FluidFrame& coarse,
                    std::vector<float>& trace, std::vector<float>& state_planes,
                    std::vector<const float*>& sources) const;

  FluidConfig config_;
  std::unique_ptr<Simulator> simulator_;
  std::string trace_hash_;
  int trace_channels_ = 0;  // ours: the whole trace; the baseline: none
  int input_channels_ = 0;
  WhiteningStats whitening_;
  std::unique_ptr<DenoiseNet> net_;
};

// The training loss: dye_weight times the mean squared error of the dye channels plus that of
// the state channels (each a mean over its channels; dye_weight 1 is the released loss), with
// its gradient. `dye` and `state` are the two unweighted terms.
struct FluidLoss {
  double value = 0, dye = 0, state = 0;
  Tensor grad;
};
FluidLoss fluid_loss(const Tensor& prediction, const Tensor& target, int substeps, double dye_weight = 1);

}  // namespace st
