#include "compiler/passes/trace_order.h"

#include <algorithm>
#include <stdexcept>

namespace st {

std::vector<NodeId> depth_first_order(const Program& program) {
  const Graph& g = program.graph;
  std::vector<bool> numbered(g.size(), false);
  std::vector<NodeId> order;
  // Explicit stack of nodes to expand; expanding numbers the unnumbered children first,
  // then expands them in argument order (so push them in reverse).
  std::vector<NodeId> to_expand;
  auto number = [&](NodeId id) {
    if (numbered[id]) return false;
    numbered[id] = true;
    order.push_back(id);
    return true;
  };
  auto expand_from = [&](NodeId root) {
    to_expand.push_back(root);
    while (!to_expand.empty()) {
      const NodeId id = to_expand.back();
      to_expand.pop_back();
      const Node& n = g[id];
      NodeId fresh[3];
      int count = 0;
      for (int k = 0; k < n.num_args; ++k)
        if (number(n.arg(k))) fresh[count++] = n.arg(k);
      for (int k = count; k-- > 0;) to_expand.push_back(fresh[k]);
    }
  };
  for (const Output& o : program.outputs)
    for (NodeId c : o.components)
      if (c < g.size() && number(c)) expand_from(c);
  return order;
}

PassOutcome order_trace(Program& program, const std::string& order) {
  PassOutcome out;
  if (order == "program") {
    std::stable_sort(program.trace.begin(), program.trace.end());
    out.note = "program order";
  } else if (order == "depth_first") {
    const std::vector<NodeId> dfs = depth_first_order(program);
    std::vector<uint32_t> position(program.graph.size(), UINT32_MAX);
    for (size_t i = 0; i < dfs.size(); ++i) position[dfs[i]] = static_cast<uint32_t>(i);
    // Trace nodes not reachable from an output (e.g. summaries) go last, in node order.
    std::stable_sort(program.trace.begin(), program.trace.end(), [&](NodeId a, NodeId b) {
      if (position[a] != position[b]) return position[a] < position[b];
      return a < b;
    });
    out.note = "depth-first order from the outputs";
  } else {
    throw std::invalid_argument("unknown trace order '" + order + "' (expected program or depth_first)");
  }
  return out;
}

}  // namespace st
