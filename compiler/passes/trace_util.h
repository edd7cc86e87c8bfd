// Shared helpers of the trace passes: what a pass reports, filtering the trace list while
// keeping its order, users of nodes, and where a node sits in the loop nest.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "compiler/ir.h"

namespace st {

// What one pass did to Program::trace.
struct PassOutcome {
  size_t removed = 0;
  std::string note;  // a short human-readable remark (merged counts, loop classes, ...)
};

// Keeps the trace entries for which `keep` is true, in order; returns how many were removed.
size_t filter_trace(Program& program, const std::function<bool(NodeId)>& keep);

// For each node, the nodes that use it as an operand (in program order).
std::vector<std::vector<NodeId>> node_users(const Graph& graph);

// True if `node` was computed inside loop `loop` (directly or in a loop nested in it).
// On success, *iteration (if given) is the iteration of `loop` it belongs to.
bool node_in_loop(const Program& program, NodeId node, int loop, int* iteration = nullptr);

// The chain of (loop, iteration) pairs from the innermost loop of `node` outwards.
std::vector<LoopContext> loop_chain(const Program& program, NodeId node);

}  // namespace st
