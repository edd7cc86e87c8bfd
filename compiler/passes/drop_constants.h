// Pass "constants": drops trace nodes whose value is the same at every pixel of a frame —
// those computed only from literal constants and Uniform inputs (iTime, iResolution, ...).
// Such a channel carries no per-pixel information; whitening would map it to one value.
#pragma once

#include <vector>

#include "compiler/passes/trace_util.h"

namespace st {

// varying[id] is true if node id can differ between pixels of one frame.
std::vector<bool> pixel_varying_nodes(const Program& program);

PassOutcome drop_constants(Program& program);

}  // namespace st
