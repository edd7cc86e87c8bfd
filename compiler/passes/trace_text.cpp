#include "compiler/passes/trace_text.h"

#include <sstream>

namespace st {

std::string trace_to_text(const Program& program) {
  const Graph& g = program.graph;
  std::ostringstream os;
  for (size_t i = 0; i < program.trace.size(); ++i) {
    const NodeId id = program.trace[i];
    const Node& n = g[id];
    os << i << "\t%" << id << " = " << op_name(n.op) << ' ' << type_name(n.type);
    for (int k = 0; k < n.num_args; ++k) os << (k ? ", %" : " %") << n.arg(k);
    if (n.op == Op::Input || n.op == Op::Texture) os << " [" << n.imm << ']';
    os << '\t' << g.name_of(id) << '\t'
       << (n.loc.file < g.files.size() ? g.files[n.loc.file] : std::string("?")) << ':' << n.loc.line << ':'
       << n.loc.col;
    if (n.loop.loop >= 0) os << "\tloop " << n.loop.loop << " iter " << n.loop.iteration;
    if (n.blackbox >= 0) os << "\tbb " << n.blackbox;
    if (n.guard != kNoNode) os << "\tguard %" << n.guard;
    os << '\n';
  }
  return os.str();
}

}  // namespace st
