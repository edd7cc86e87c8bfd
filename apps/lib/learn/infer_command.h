// `infer`: runs a trained denoiser on one test view and, given a reference, scores it
// against the 1-spp input and equal-time supersampling (evaluation.h). The command line is
// in apps/infer.cpp; what it does is here.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace st {

struct InferOptions {
  std::string model, shader, test_set, out, png, ref, ref_cache, metrics_json, metrics_csv, baseline, side_png;
  long camera_seed = -1;
  int index = 0, threads = 0;
  bool no_supersampling = false;
  std::string precision = "auto";  // the network's arithmetic: auto | fp32 | bf16 (nn/bf16_net.h)
  bool whole_input = false;        // render the whole input at once, not band by band (comparisons)
  // Feature importance instead of a denoised image (importance_command.h).
  std::string importance, importance_plot;
  int images = 0;           // test images from `index` on; 0 = the rest of the test set
  int importance_top = 20;  // bars in the chart
  // A sequence instead of one image (paper Appendix F's test): `frames` frames at t0 + i/30,
  // each denoised on its own, or by a temporal model from the two before it; -o and --png
  // name frame i with "_<i>" before the extension.
  int frames = 0;
  std::string animation;    // the sequence as one animated GIF (1 spp | ours | reference with one)
  // A simulation model (train --task boids, fluid): its task's test (apps/lib/sim/
  // boids_evaluation.h, fluid_evaluation.h) of it and the `compare` models, written to `report`.
  std::vector<std::string> compare;
  std::string report;
};

void add_infer_options(CLI::App& app, InferOptions& o);

// Refuses what it cannot do before any work (UsageError, apps/lib/cli.h) and writes every
// output after the work, so a failure leaves none of them. With --importance runs
// run_importance (importance_command.h) instead, and for a simulation model its task's test.
// Returns the exit status.
int run_infer(const InferOptions& o);

}  // namespace st
