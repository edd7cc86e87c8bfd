#include "compiler/passes/drop_blackbox_internals.h"

namespace st {

PassOutcome drop_blackbox_internals(Program& program) {
  const Graph& g = program.graph;
  std::vector<bool> is_return(g.size(), false);
  for (const BlackBoxCall& call : program.blackbox_calls)
    for (NodeId r : call.returns)
      if (r < g.size()) is_return[r] = true;

  std::vector<bool> read_outside(g.size(), false);
  for (NodeId id = 0; id < g.size(); ++id) {
    const Node& n = g[id];
    if (n.blackbox >= 0) continue;
    for (int k = 0; k < n.num_args; ++k) read_outside[n.arg(k)] = true;
  }
  for (const Output& o : program.outputs)
    for (NodeId c : o.components)
      if (c < g.size()) read_outside[c] = true;

  size_t hidden_returns = 0;
  PassOutcome out;
  out.removed = filter_trace(program, [&](NodeId id) {
    const Node& n = g[id];
    if (n.blackbox < 0) return true;
    if (is_return[id] && read_outside[id]) return true;
    if (is_return[id]) ++hidden_returns;
    return false;
  });
  out.note = std::to_string(program.blackbox_calls.size()) + " black-box calls; " + std::to_string(hidden_returns) +
             " returns hidden inside other black boxes";
  return out;
}

}  // namespace st
