#include "apps/lib/sim/fluid_data.h"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "apps/lib/progress.h"

namespace st {

namespace {

// A smooth periodic field on the grid: a sum of `modes` random low Fourier modes.
class RandomModes {
 public:
  RandomModes(int modes, std::mt19937_64& rng) {
    std::uniform_int_distribution<int> k(-3, 3);
    std::uniform_real_distribution<double> phase(0.0, 2 * std::numbers::pi), amplitude(0.3, 1.0);
    for (int i = 0; i < modes; ++i) {
      Mode m{k(rng), k(rng), phase(rng), amplitude(rng)};
      if (m.kx == 0 && m.ky == 0) m.kx = 1;
      modes_.push_back(m);
    }
  }
  // Values in about [-1, 1]; u, v in [0, 1).
  double operator()(double u, double v) const {
    double sum = 0, norm = 0;
    for (const Mode& m : modes_) {
      sum += m.amplitude * std::sin(2 * std::numbers::pi * (m.kx * u + m.ky * v) + m.phase);
      norm += m.amplitude;
    }
    return sum / norm;
  }

 private:
  struct Mode {
    int kx, ky;
    double phase, amplitude;
  };
  std::vector<Mode> modes_;
};

}  // namespace

FluidFrame fluid_step(const Simulator& simulator, const FluidFrame& from, double time, int frames,
                      std::vector<float>* trace) {
  const int rows = int(from.fluid.size() / kAgentStateSize) / simulator.agents();
  const std::vector<float> dt(size_t(rows), fluid_step_length(frames));
  FluidFrame next;
  simulator.step(from.fluid, dt, next.fluid, trace, StepExtras{from.dye, &next.dye, float(time)});
  return next;
}

FluidFrame random_fluid_start(int grid, std::mt19937_64& rng) {
  const RandomModes vx(3, rng), vy(3, rng), r(4, rng), g(4, rng), b(4, rng);
  FluidFrame f;
  const size_t cells = size_t(grid) * grid;
  f.fluid.resize(cells * 4);
  f.dye.resize(cells * 4);
  for (int y = 0; y < grid; ++y)
    for (int x = 0; x < grid; ++x) {
      const double u = (x + 0.5) / grid, v = (y + 0.5) / grid;
      float* s = f.fluid.data() + (size_t(y) * grid + x) * 4;
      s[0] = float(vx(u, v)), s[1] = float(vy(u, v)), s[2] = 1.0f, s[3] = 0.0f;
      float* d = f.dye.data() + (size_t(y) * grid + x) * 4;
      d[0] = float(0.5 + 0.5 * r(u, v)), d[1] = float(0.5 + 0.5 * g(u, v)), d[2] = float(0.5 + 0.5 * b(u, v));
      d[3] = 1.0f;
    }
  return f;
}

FluidSequences simulate_fluid(const Simulator& simulator, int grid, int sequences, int warmup, int frames,
                              uint64_t seed, std::ostream* log) {
  if (simulator.agents() != grid) throw std::invalid_argument("simulate_fluid: the simulator is not of this grid");
  FluidSequences data;
  data.sequences = sequences, data.frames = frames, data.grid = grid;
  data.frame_data.reserve(size_t(sequences) * frames);
  for (int q = 0; q < sequences; ++q) {
    std::mt19937_64 rng(derive_simulation_seed(seed, uint64_t(q)));
    double time = std::uniform_real_distribution<double>(0.0, 600.0)(rng);
    FluidFrame state = random_fluid_start(grid, rng);
    for (int f = 0; f < warmup; ++f, time += 1.0 / 60.0) state = fluid_step(simulator, state, time, 1);
    data.start_time.push_back(time);
    for (int f = 0; f < frames; ++f, time += 1.0 / 60.0) {
      data.frame_data.push_back(state);
      if (f + 1 < frames) state = fluid_step(simulator, state, time, 1);
    }
    if (log) progress(log, "  fine simulation: sequence " + std::to_string(q + 1) + "/" + std::to_string(sequences), false);
  }
  if (log)
    progress(log, "  fine simulation: " + std::to_string(sequences) + " sequences x " + std::to_string(frames) +
                      " frames of " + std::to_string(grid) + "x" + std::to_string(grid),
             true);
  return data;
}

std::vector<FluidSample> spaced_fluid_samples(const FluidSequences& data, int substeps, int spacing) {
  std::vector<FluidSample> samples;
  for (int q = 0; q < data.sequences; ++q)
    for (int f = 0; f + substeps < data.frames; f += spacing) samples.push_back({q, f});
  return samples;
}

FluidSample draw_fluid_sample(const FluidSequences& data, int substeps, std::mt19937_64& rng) {
  if (data.frames <= substeps) throw std::invalid_argument("fluid: the sequences are shorter than a coarse step");
  const int q = std::uniform_int_distribution<int>(0, data.sequences - 1)(rng);
  const int f = std::uniform_int_distribution<int>(0, data.frames - 1 - substeps)(rng);
  return {q, f};
}

}  // namespace st
