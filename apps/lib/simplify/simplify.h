// Automatic shader simplification (`shadec simplify`): a greedy search over edits of the
// shader's graph (apps/lib/simplify/graph_edit.h) that trades estimated cost
// (apps/lib/simplify/cost_model.h) for image error against the original.
//
// Candidates: cutting each loop to 1/8, 2/8, ... 7/8 of its iterations (with and without a
// fitted extrapolation of its final values), and, for the nodes whose exclusive subgraph
// costs most, their mean as a constant and robust polynomial fits of degree 1 and 2 in the
// per-pixel inputs they depend on (apps/lib/simplify/surrogate_fit.h). Fits use frames of
// the settings' "train" cameras; errors, frames of its "validation" cameras, rendered at a
// reduced size with the same jitter as the original so that only the edit's error remains.
// The search is lazy greedy: each step takes the candidate that adds least error per unit
// of cost saved (savings past the budget count for nothing), re-scoring a candidate in the
// current variant before taking it; then each loop cut taken gives back the iterations the
// budget leaves room for, where that lowers the error.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "apps/lib/learn/shader_setup.h"
#include "apps/lib/simplify/graph_edit.h"

namespace st {

struct SimplifyOptions {
  double budget = 0.5;      // stop at this fraction of the original's estimated cost
  int fit_views = 2;        // "train" camera draws whose pixels the fits sample
  int error_views = 3;      // "validation" camera draws the error is measured on
  int width = 160;          // width of the evaluation frames (height keeps the aspect)
  int spp = 1;
  uint64_t seed = 1;
  int max_node_candidates = 24;
  int max_fit_samples = 4096;
  int timing_repeats = 3;   // rounds of timing every point (the median is kept)
  int timing_width = 0;     // width of the one frame timed (0: the settings' image width)
  int threads = 0;
  std::function<void(const std::string&)> log;  // progress lines; may be empty
  // Another simplification of the same shader (a hand-made one) to score on the same frames;
  // its cost fraction becomes the budget when use_compared_cost is set.
  const Program* compared = nullptr;
  bool use_compared_cost = false;
};

struct VariantPoint {
  std::vector<size_t> edits;  // indices into SimplifyResult::candidates, in the order taken
  size_t changed = 0;         // the candidate this point took or refined (path[0]: none)
  double cost = 0;            // estimated (cost_model.h)
  double cost_fraction = 1;   // of the original's
  double mse = 0;             // colour, clamped to [0, 1], against the original's frames
  double flip = 0;            // mean ꟻLIP against the original's frames
  double seconds = 0;         // median time of rendering one frame (SimplifyOptions::timing_width)
  size_t nodes = 0;
};

struct SimplifyResult {
  Program original;                // the shader as the edits see it (dead nodes dropped)
  std::vector<Edit> candidates;
  std::vector<VariantPoint> path;  // path[0] is the original; each next point adds or refines one edit
  size_t chosen = 0;               // the first point within the budget (the last if none is)
  bool within_budget = false;
  int evaluations = 0;             // variants rendered by the search
  std::optional<VariantPoint> compared;  // SimplifyOptions::compared, scored (edits empty)
  double budget = 0;               // the cost fraction the search stopped at

  std::vector<Edit> edits_of(const VariantPoint& point) const;
};

// Compiles scene.shader_path again, keeping the loop values a cut reads (CompileOptions::
// keep_loop_values); the scene gives the settings, cameras and renderer setup.
SimplifyResult simplify(const DenoiseScene& scene, const SimplifyOptions& options);

}  // namespace st
