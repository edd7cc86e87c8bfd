// Pass "duplicates": a value may enter the trace only once. The hash-consing builder already
// merged structurally identical nodes while lowering (reported from Program::builder_merged);
// this pass also merges what hash-consing cannot see:
//   - the same node listed twice in the trace;
//   - commutative ops with swapped operands (a+b vs b+a, min, max, ==, &&, ...);
//   - Select(c, a, a), which is a.
// First occurrence in trace order wins.
#pragma once

#include "compiler/passes/trace_util.h"

namespace st {

PassOutcome drop_duplicates(Program& program);

}  // namespace st
