// The boids experiment's protocol (paper §5.4, Appendix E; docs/REPRODUCTION.md §25): data,
// network, training and test, as one config that `train --task boids` resolves from a preset
// and writes to the model's config.json. Every deviation from the released numbers is named
// at its field, with its reason.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json_fwd.hpp>

namespace st {

struct BoidsConfig {
  std::string program = "shaders/boids.glsl";
  std::string features = "trace";  // trace (ours) or io (the I/O baseline: next and current state)
  int boids = 40;

  // Fine trajectories of 1/120 s steps from random starts, one set per split (data_seed).
  // Released: one set of 1,790,000 / 85,000 / 10,000 steps; here flocks x steps, so that a
  // step of all flocks is one executor call.
  int train_flocks = 64, train_steps = 4000;
  int validation_flocks = 8, validation_steps = 2000;
  // The test trajectories are twice the rollouts' span, so that rollout starts spread over
  // the flocks' life rather than all starting near rest.
  int test_flocks = 20, test_steps = 6000;

  // Step multipliers m of the coarse step (m/120 s) while training: P(m) ∝ decay^−m on [lo, hi].
  int m_lo = 20, m_hi = 64;
  double m_decay = 1.055;

  // Network (nn/boids_net.h): K is 48 for ours; the I/O baseline's width matches the weights
  // of ours at the released trace length (docs/REPRODUCTION.md §20: 1173).
  int first_width = 48;
  int io_first_width = 1173;

  // Released: batch 1000, 200 epochs of 500 steps, Adam 1e-4. The cpu preset takes about a
  // tenth of the samples at a higher rate (2 cores; calibrated by experiments/boids/run.sh).
  int batch = 128, epochs = 40, steps_per_epoch = 250;
  double learning_rate = 3e-4;
  int whitening_samples = 512;  // training samples whose inputs give the whitening statistics
  int validation_spacing = 65;  // validation starts every this many fine steps, each with every m

  // Test: single steps from test_starts starts for m = 1..test_m_max; rollouts of
  // rollout_steps coarse steps of rollout_m from `rollouts` starts.
  int test_starts = 100, test_m_max = 128;
  int rollouts = 200, rollout_steps = 150, rollout_m = 20;

  uint64_t seed = 1;       // weights, sample draws, boid permutations
  uint64_t data_seed = 1;  // trajectories and test starts
};

// quick (a test's minute), cpu (the committed experiment), paper (the released numbers).
// Throws std::invalid_argument for another name.
BoidsConfig boids_preset(const std::string& name);

// The fine step and the coarse step of multiplier m, in seconds.
inline float boids_step_length(int m) { return float(double(m) / 120.0); }

nlohmann::json to_json(const BoidsConfig& config);
// Throws std::runtime_error naming a missing or mistyped field.
BoidsConfig boids_config_from_json(const nlohmann::json& j);

}  // namespace st
