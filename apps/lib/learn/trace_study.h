// The trace-subsampling study of the paper's §6.2 and Appendix J, read back from its run
// directories (experiments/trace_analysis/run.sh): for each shader, models trained on N = T/k
// trace channels chosen by Oracle (the highest importance scores of a full-trace model),
// Uniform and Opponent (the lowest), next to the Full Trace and RGBx models. Per model: the
// test ꟻLIP relative to RGBx's (the paper's relative error) and the time of shader with
// trace + whitening + network relative to the Full Trace model's.
#pragma once

#include <string>
#include <vector>

namespace st {

struct SubsampledRun {
  std::string strategy;    // oracle | uniform | opponent
  int divisor = 2;         // N = T / divisor
  std::string shader_dir;  // RUNS/<shader> of its variant: trace-s<seed>/ under it
};

struct TraceStudy {
  std::string shader;
  std::string full_dir;  // RUNS/<shader> of the full-trace variant: trace-s<seed>/ and rgbx-s<seed>/
  std::vector<SubsampledRun> runs;
};

// Markdown: a table per shader, then the Appendix J tests over every (shader, N) that has
// both strategies of a comparison: "Oracle beats Uniform" (the ratio of relative errors
// Uniform / Oracle above 1) and "Uniform beats Opponent" (Opponent / Uniform above 1), each
// by the exact one-sided sign-flip test on the log ratios, at the Bonferroni-corrected level
// 0.05 / 2. Writes the Figure 8 plot of each shader as FIGURE_DIR/<shader>.png (when
// figure_dir is not empty), linked as <shader>.png: the markdown belongs beside it. Models without test scores are listed as missing. Throws
// std::runtime_error naming a malformed file.
std::string trace_study_markdown(const std::vector<TraceStudy>& studies, const std::string& figure_dir);

// The one-sided p-value of the exact sign-flip (paired permutation) test of "the mean of x is
// above 0": the share of the 2^n sign assignments of |x_i| whose mean is at least x's mean
// (all of them up to n = 20; beyond, 2^20 assignments drawn with a fixed seed). 1 when empty.
double sign_flip_p_value(const std::vector<double>& x);

}  // namespace st
