// The fluid test (paper Appendix I, Figure 10; docs/REPRODUCTION.md §27): coarse steps from
// every test_spacing-th frame of the test sequences, scored against the fine simulation for
// the uncorrected coarse step (its dye blended over the fine frames, as the models' base) and
// each trained model. `infer --model DIR [--compare DIR...] --report OUT` runs it.
//
// Errors: the dye's mean squared error over the fine frames; the end state's, each channel
// divided by its variance over the test references (one scale for every method); their sum
// (the released loss); and ꟻLIP of the dye averaged over the fine frames (the paper averages
// LPIPS over its 10 frames).
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace st {

struct FluidMethodScores {
  std::string name;  // "coarse" or the model's features and seed
  long seed = -1;
  double dye_weight = 1;  // the model's training loss weight of the dye (FluidConfig)
  double loss = 0, dye_mse = 0, state_error = 0, flip = 0;  // means over the test samples
  std::vector<double> dye_mse_by_frame;                     // per fine frame 1..substeps
  std::vector<double> sample_loss;                          // per test sample
  std::vector<float> picture;                               // the first sample's last frame: 3 planes, rows from the top
};

struct FluidReport {
  int grid = 0, substeps = 0, samples = 0;
  std::vector<float> reference_picture;  // as FluidMethodScores::picture
  std::vector<FluidMethodScores> methods;  // coarse first, then the models in the order given
};

// Throws std::runtime_error when a directory is no fluid model or the models were trained on
// different data (their test sets would differ).
FluidReport evaluate_fluid(const std::vector<std::string>& model_dirs, int threads, std::ostream* log);

// OUT/scores.csv (per method and sample), OUT/summary.md and OUT/comparison.png (Figure 10:
// the last fine frame of one test sample, coarse | each model | fine reference).
void write_fluid_report(const FluidReport& report, const std::string& out_dir);
std::string fluid_summary_markdown(const FluidReport& report);

}  // namespace st
