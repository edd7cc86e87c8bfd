// What a shader costs, estimated from its graph: the work `shadec simplify` trades against
// image error. Each live node costs its op's weight (an add 1, a division or square root a
// few, a transcendental or texture read more); the sum is the estimate. It ignores what the
// executor skips where every lane of a chunk has left a loop, so simplify reports measured
// render time next to it.
#pragma once

#include <vector>

#include "compiler/ir.h"

namespace st {

double op_weight(Op op);

// Sum of op_weight over the nodes that reach an output (or are kept by DCE's rules: guards
// and loop masks of kept nodes). `program` need not be DCE'd: a copy is.
double estimated_cost(const Program& program);
// The same for a program with no dead nodes (after DCE or apply_edits), without the copy.
double live_cost(const Program& program);

// For every node, the cost of the nodes that are computed only for it: those whose every
// path to an output passes through it (its post-dominator subtree, itself included). What
// replacing the node by something free would save, a lower bound where loop masks or
// guards keep part of that subtree alive. Dead nodes get 0.
std::vector<double> dominated_costs(const Program& program);

}  // namespace st
