// A stable, printable form of a Program (golden tests, `shadec info --graph`,
// `--dump-after`), and a Graphviz export.
//
// Text form, one item per line:
//   input <slot> <name>.<component> <uniform|fragcoord|perpixel> <type>
//   %<id> = <type> <Op> [operands|immediate] [; "name"] [@line:col] [loop L#i] [guard %g] [bb B]
//   output <name> %a %b ...
//   loop <L> @line:col parent <P>#<i> iterations <N> class <auto|iterative|plain>
//     active %a ... / carried <name> before %b after %x %y ... [used_after_loop]
//   blackbox <B> <function> @line:col returns %r ...
//   trace <count> %t ...
#pragma once

#include <string>

#include "compiler/ir.h"

namespace st {

std::string node_to_text(const Graph& graph, NodeId id);
std::string graph_to_text(const Program& program);
std::string graph_to_dot(const Program& program);

}  // namespace st
