// Text form of the trace for --dump-after: one line per channel with the node that computes
// it, its operands and where it came from, so a person can see what a pass kept.
#pragma once

#include <string>

#include "compiler/ir.h"

namespace st {

// "index  %node = Op type %a, %b  [imm]  name  file:line:col  loop L iter I  bb B  guard %g"
std::string trace_to_text(const Program& program);

}  // namespace st
