// Pass "every_nth": keeps every n-th trace candidate (positions 0, n, 2n, ...) before any
// other pass, as the paper's released implementation thinned long traces at compile time
// (its Trippy Heart models use n = 2). Off (n = 1) unless a shader's settings ask for it.
#pragma once

#include "compiler/passes/trace_util.h"

namespace st {

PassOutcome keep_every_nth(Program& program, int n);

}  // namespace st
