// Edits of a compiled shader's graph that make it cheaper, for `shadec simplify`. Each edit
// says, for some nodes of the original Program, what every reader of the node reads instead:
//   - a constant (a value nearly constant over the camera distribution),
//   - a fitted polynomial of a few per-pixel inputs (a surrogate of an expensive value),
//   - an earlier value, or an extrapolation from it (a loop cut to fewer iterations: its
//     final values become those after iteration k, optionally corrected by a fitted scale of
//     what the loop added).
// apply_edits rebuilds the graph once with every replacement in place and drops what no
// output reads any more, so a set of edits is always applied to the original program.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "compiler/ir.h"

namespace st {

// sum_k coefficients[k] * prod_j x'_j ^ terms[k][j], with x'_j = (x_j - offset[j]) * scale[j]
// and x_j the value of Program::inputs[inputs[j]] (an f32 input of the original program).
struct Polynomial {
  std::vector<uint32_t> inputs;
  std::vector<double> offset, scale;
  std::vector<std::vector<uint8_t>> terms;
  std::vector<double> coefficients;

  double evaluate(std::span<const double> x) const;  // x[j]: the value of inputs[j]
  // Every monomial of total degree <= degree in `count` variables, constant term first.
  static std::vector<std::vector<uint8_t>> all_terms(size_t count, int degree);
};

struct Replacement {
  enum class Kind { Constant, Polynomial, Alias, Extrapolate };
  Kind kind = Kind::Constant;
  NodeId node = kNoNode;  // the original node; all its readers read the replacement
  float value = 0;        // Constant
  Polynomial polynomial;  // Polynomial
  NodeId source = kNoNode, before = kNoNode;  // Alias: source; Extrapolate: before + (source - before) * scale
  float scale = 1;
};

struct Edit {
  std::string label;  // what it does, for tables and the emitted shader's comment block
  std::vector<Replacement> replacements;
  std::vector<std::pair<int32_t, int>> loop_limits;  // (Program::loops index, iterations kept)
};

// The original program with every edit applied (a later edit's replacement of a node wins),
// dead nodes dropped, Program::trace set to every live non-constant node (as after lowering).
// Throws std::invalid_argument for a replacement that names a node outside the graph, or an
// alias to a node that does not come before the one it replaces.
Program apply_edits(const Program& original, std::span<const Edit> edits);

// Loops grouped by source location: an inlined or nested loop has one LoopInfo per unrolled
// instance, and a cut applies to all of them.
struct LoopGroup {
  SourceLoc loc;
  std::vector<int32_t> loops;  // Program::loops indices
  int iterations = 0;          // the most any instance runs
};
std::vector<LoopGroup> loop_groups(const Program& program);

// The edit that keeps at most `iterations` iterations of every loop of `group`: readers of a
// carried value's final value read its value after the last kept iteration. `scales`, when
// given, holds one factor per (instance, carried value) in group order that extrapolates what
// the kept iterations added (Replacement::Kind::Extrapolate); empty means no correction.
Edit truncate_loop(const Program& program, const LoopGroup& group, int iterations,
                   std::span<const float> scales = {});
// The (final, kept) node pairs truncate_loop rewires, in the order `scales` follows.
struct CarriedCut {
  NodeId final_value, kept_value, before;
};
std::vector<CarriedCut> carried_cuts(const Program& program, const LoopGroup& group, int iterations);

}  // namespace st
