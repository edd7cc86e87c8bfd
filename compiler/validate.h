// The invariants of a Program (compiler/ir.h) that every later stage relies on, checked in
// one place: the tests run it after lowering and after every trace pass
// (TracePipelineOptions::validate_each_pass), so that a pass that breaks the graph is named
// where it does, not found later in the executor or a manifest.
#pragma once

#include <string>
#include <vector>

#include "compiler/ir.h"

namespace st {

// Every violated invariant, one line each ("node 17 (Add): argument 1 is node 20, not an
// earlier one"); empty for a valid program. Checked: arity and argument order (arguments
// precede their users), operand and result types of each op family, input slots, names,
// loop and black-box indices, guards, outputs, trace channels (valid nodes), loop
// records, black-box returns and the channels textures read.
std::vector<std::string> validate(const Program& program);

}  // namespace st
