// The fluid data (paper Appendix I; docs/REPRODUCTION.md §27): fine-step sequences of
// shaders/fluid.glsl on a periodic grid from random starts, and the samples a batch is made of.
// Everything is a function of its seed.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <random>
#include <vector>

#include "apps/lib/sim/fluid_config.h"
#include "apps/lib/sim/seeds.h"
#include "runtime/simulation.h"

namespace st {

// Per cell 4 fluid values (velocity.xy, density, vorticity) and 4 dye values (rgb, 1), lanes
// row-major from the bottom row, as the simulator lays out its table.
struct FluidFrame {
  std::vector<float> fluid, dye;
};

struct FluidSequences {
  int sequences = 0, frames = 0, grid = 0;
  std::vector<FluidFrame> frame_data;  // sequences x frames: the frames kept after the warm-up
  std::vector<double> start_time;      // per sequence: iTime of its frame 0
  const FluidFrame& frame(int sequence, int f) const { return frame_data[size_t(sequence) * frames + size_t(f)]; }
  double time(int sequence, int f) const { return start_time[size_t(sequence)] + f / 60.0; }
};

// One step of `frames` fine frames (iTimeDelta = frames/60 s) from `from` at iTime `time`.
// With `trace`, the program's trace planes (channel-major, one value per cell).
FluidFrame fluid_step(const Simulator& simulator, const FluidFrame& from, double time, int frames,
                      std::vector<float>* trace = nullptr);

// A random start: a smooth random velocity (a few Fourier modes of the torus, up to about a
// cell per frame), density 1, no vorticity, and a smooth random dye.
FluidFrame random_fluid_start(int grid, std::mt19937_64& rng);

// `sequences` random starts with random jet phases (start times), each warmed up and then
// kept for `frames` fine frames.
FluidSequences simulate_fluid(const Simulator& simulator, int grid, int sequences, int warmup, int frames,
                              uint64_t seed, std::ostream* log = nullptr);

// One learning example: the frame a coarse step starts from; its targets are the next
// substeps frames of the same sequence.
struct FluidSample {
  int sequence = 0, frame = 0;
};
std::vector<FluidSample> spaced_fluid_samples(const FluidSequences& data, int substeps, int spacing);
FluidSample draw_fluid_sample(const FluidSequences& data, int substeps, std::mt19937_64& rng);

}  // namespace st
