// The temporal experiment's tables (paper Appendix F, Table 2; experiments/temporal/run.sh):
// the metrics that `infer --frames N --metrics-json` writes for each test sequence, averaged
// per model: the last frame's errors, how much the last two outputs differ, and the mean
// difference of consecutive outputs next to that of the references.
#pragma once

#include <string>
#include <vector>

namespace st {

struct SequenceModel {
  std::string label;
  std::string dir;  // one infer --frames metrics JSON per test sequence
};

struct SequenceSummary {
  std::string label;
  int sequences = 0, frames = 0;
  double psnr = 0, ssim = 0, flip = 0, mse = 0;   // the last frame, means over the sequences
  double last_pair_mse = 0, last_pair_flip = 0;    // the last two outputs against each other
  double adjacent_mse = 0, reference_adjacent_mse = 0;
};

// Reads every *.json of model.dir; throws std::runtime_error naming a file that is not such a
// report, or a directory without any.
SequenceSummary summarise_sequences(const SequenceModel& model);

// The table of the models, then one line per ratio "A/B" (labels of the models) with A's
// figures over B's. Throws std::runtime_error for a ratio naming an unknown label.
std::string sequence_markdown(const std::vector<SequenceSummary>& models, const std::vector<std::string>& ratios);

}  // namespace st
