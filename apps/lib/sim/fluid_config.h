// The fluid experiment's protocol (paper Appendix I; docs/REPRODUCTION.md §27): a coarse step of
// `substeps` fine steps of shaders/fluid.glsl, and a network that predicts from it the dye of
// every fine step in between and the fluid state at its end. One config that `train --task
// fluid` resolves from a preset and writes to the model's config.json. The paper gives no
// numbers for this experiment beyond its shape (7 state channels, 10 steps, the Figure-3
// network); the sizes here are ours, chosen for 2 cores.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json_fwd.hpp>

namespace st {

struct FluidConfig {
  std::string program = "shaders/fluid.glsl";
  std::string features = "trace";  // trace (ours) or io (the baseline: the step's input and output state)
  int grid = 64;                   // cells per side of the periodic grid
  int substeps = 10;               // fine steps of 1/60 s per coarse step

  // Fine sequences from random starts (a smooth random velocity and dye, a random start time
  // of the jets' path), warmed up for warmup_frames before their frames are kept.
  int warmup_frames = 120;
  int train_sequences = 12, train_frames = 300;
  int validation_sequences = 2, validation_frames = 150;
  int test_sequences = 3, test_frames = 150;

  // Network: the Figure-3 network (nn/model.h) with 34 outputs; K is 48 for ours and the
  // baseline's K matches the first layer's weights of ours (width_for_baseline).
  int first_width = 48;
  int batch = 4, epochs = 30, steps_per_epoch = 100;
  double learning_rate = 3e-4;
  // Weight of the dye term in the training loss; 1 is the released loss. The end state is
  // learnt in whitened units and the dye in its own [0, 1], so with 1 the state's error
  // outweighs the dye's and the dye is hardly learnt (experiments/fluid/NOTES.md); preset
  // cpu_balanced weights it 100.
  double dye_weight = 1;
  int whitening_samples = 16;
  int validation_spacing = 10;  // a validation sample every this many frames of each sequence
  int test_spacing = 10;

  uint64_t seed = 1;       // weights and batch draws
  uint64_t data_seed = 1;  // the sequences
};

// quick (a test's minute), cpu (the committed experiment), cpu_balanced (cpu with the dye
// weighted 100). Throws std::invalid_argument for another name.
FluidConfig fluid_preset(const std::string& name);

inline constexpr int kFluidStateChannels = 4;  // velocity.xy, density, vorticity
inline constexpr int kFluidDyeChannels = 3;
inline float fluid_step_length(int frames) { return float(frames) / 60.0f; }
// What the network predicts: the dye of each of the substeps fine frames, then the state at the end.
inline int fluid_output_channels(const FluidConfig& c) { return kFluidDyeChannels * c.substeps + kFluidStateChannels; }

nlohmann::json to_json(const FluidConfig& config);
// Throws std::runtime_error naming a missing or mistyped field.
FluidConfig fluid_config_from_json(const nlohmann::json& j);

}  // namespace st
