// Dead-node elimination: keeps the nodes that reach an output (plus the guards and loop
// masks of kept nodes, which the executor and the trace passes read), renumbers them in
// program order, and remaps every id held by the Program. Also compacts Program::inputs to
// the slots still read and sets Program::trace to every kept non-constant node.
#pragma once

#include "compiler/ir.h"

namespace st {

void eliminate_dead_nodes(Program& program);

}  // namespace st
