#include "compiler/passes/drop_constants.h"

namespace st {

std::vector<bool> pixel_varying_nodes(const Program& program) {
  const Graph& g = program.graph;
  std::vector<bool> varying(g.size(), false);
  for (NodeId id = 0; id < g.size(); ++id) {
    const Node& n = g[id];
    if (n.op == Op::Const) continue;
    if (n.op == Op::Input) {
      // An out-of-range slot is a malformed program; treat it as varying rather than
      // silently dropping a channel.
      varying[id] = n.imm >= program.inputs.size() || program.inputs[n.imm].kind != InputKind::Uniform;
      continue;
    }
    // Operands precede users, so one forward sweep suffices. A texture read at uniform
    // coordinates is the same texel everywhere, hence not varying either.
    bool v = false;
    for (int k = 0; k < n.num_args; ++k) v = v || varying[n.arg(k)];
    varying[id] = v;
  }
  return varying;
}

PassOutcome drop_constants(Program& program) {
  const std::vector<bool> varying = pixel_varying_nodes(program);
  PassOutcome out;
  out.removed = filter_trace(program, [&](NodeId id) { return varying[id]; });
  return out;
}

}  // namespace st
