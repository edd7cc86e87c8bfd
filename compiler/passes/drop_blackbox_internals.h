// Pass "blackbox": nothing computed inside a black-box call (a multi-node GLSL built-in
// such as normalize or texture, or a `#pragma shadetrace blackbox` function) is traced
// except the call's returned values (BlackBoxCall::returns), paper §3.2, docs/REPRODUCTION.md §4.
//
// A returned value is kept only where the shader itself reads it: it has a user outside
// every black box, or it is an output component. So the return of a call nested inside
// another black box (normalize inside a black-box `shade`) stays hidden, as in the paper.
#pragma once

#include "compiler/passes/trace_util.h"

namespace st {

PassOutcome drop_blackbox_internals(Program& program);

}  // namespace st
