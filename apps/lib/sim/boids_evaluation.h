// The boids test (paper §5.4, Figure 7; docs/REPRODUCTION.md §25): single coarse steps of
// m = 1..test_m_max from test starts, and rollouts of rollout_steps coarse steps of
// rollout_m, for the naive coarse step and each trained model, all on the same test
// trajectories. `infer --model DIR [--compare DIR...] --report OUT` runs it.
//
// The error of a state is the mean over boids and the 4 state values of the squared
// difference to the fine simulation after normalising positions and velocities separately
// by their standard deviation over the training trajectories (the paper's L2 on normalised
// coordinates, the same scale for every method).
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace st {

struct BoidsMethodScores {
  std::string name;                  // "coarse" (no correction) or the model's features and seed
  long seed = -1;                    // the model's training seed; -1 for the coarse step
  std::vector<double> single_step;   // per m = 1..test_m_max: mean error over the starts
  std::vector<double> rollout;       // per coarse step 1..rollout_steps: mean error over the rollouts
  std::vector<double> position_rmse; // per m: root mean squared position error, world units
  std::vector<float> path;           // rollout 0's positions: (rollout_steps + 1) x boids x 2
};

struct BoidsReport {
  int m_lo = 0, m_hi = 0;            // the training range
  int rollout_m = 0, boids = 0;
  double position_scale = 1, velocity_scale = 1;  // the standard deviations errors are divided by
  std::vector<float> fine_path;      // rollout 0 by the fine simulation, as BoidsMethodScores::path
  std::vector<BoidsMethodScores> methods;  // coarse first, then the models in the order given
};

// Throws std::runtime_error when a directory is no boids model or the models were trained on
// different data (their test sets would differ).
BoidsReport evaluate_boids(const std::vector<std::string>& model_dirs, int threads, std::ostream* log);

// OUT/single_step.csv, OUT/rollout.csv, OUT/error_by_step.png (Figure 7b), OUT/rollout.png
// (Figure 7a: fine, coarse and each model from one start, its first 80 steps) and
// OUT/summary.md (a table of the mean single-step error in and outside the training range
// and the final rollout error).
void write_boids_report(const BoidsReport& report, const std::string& out_dir);
std::string boids_summary_markdown(const BoidsReport& report);

}  // namespace st
