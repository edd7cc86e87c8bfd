// Pass "order": puts the trace in a defined order before subsampling, since uniform
// subsampling keeps every n-th channel of that order.
//   program      node order (= source/execution order after unrolling). Ours, the default:
//                a loop's iterations stay together in sequence and channel numbers follow
//                the source, which is what a person reads in the manifest.
//   depth_first  the paper's order (paper §3.2, docs/REPRODUCTION.md §2): top-down from the
//                outputs, a node numbers all its unnumbered operands in argument order before
//                expanding them one after another; later loop iterations come before earlier
//                ones.
#pragma once

#include <string>

#include "compiler/passes/trace_util.h"

namespace st {

// Throws std::invalid_argument for an unknown order name.
PassOutcome order_trace(Program& program, const std::string& order);

// Every node reachable from the outputs, numbered in the paper's depth-first order.
std::vector<NodeId> depth_first_order(const Program& program);

}  // namespace st
