// The mean_var subsampling strategy: summarises a plain loop by the mean and variance of
// each loop-carried variable over its iterations, as new graph nodes, instead of tracing
// every iteration (paper §3.2 "mean and variance").
#pragma once

#include "compiler/passes/trace_util.h"

namespace st {

// Removes every trace channel inside a plain loop and appends, for each outermost plain
// loop and each of its non-constant carried variables, two channels: mean and variance
// (max(0, E[x²] − E[x]²)) over LoopInfo::carried[v].after. Bool and integer variables are
// converted to float first. Returns the net change (removed − added) in `removed`.
PassOutcome summarise_loops(Program& program);

}  // namespace st
