// Pass "emulate" (only with TracePipelineOptions::emulate_branches): paper Appendix G.
// By default both sides of a branch and every unrolled iteration are computed and traced.
// Emulation instead writes 0 where a value was not needed: a branch not taken, or a loop
// iteration after the loop's exit condition was met. It is expressed in the graph itself:
// every trace channel v with a guard g (Node::guard) becomes a new node select(g, v, 0)
// with v's source location, name and loop context, so the executor needs no special mode.
#pragma once

#include "compiler/passes/trace_util.h"

namespace st {

// `removed` is 0; the note says how many channels were wrapped.
PassOutcome emulate_branches(Program& program);

}  // namespace st
