#include "compiler/passes/trace_util.h"

namespace st {

size_t filter_trace(Program& program, const std::function<bool(NodeId)>& keep) {
  const size_t before = program.trace.size();
  std::vector<NodeId> kept;
  kept.reserve(before);
  for (NodeId id : program.trace)
    if (keep(id)) kept.push_back(id);
  program.trace = std::move(kept);
  return before - program.trace.size();
}

std::vector<std::vector<NodeId>> node_users(const Graph& graph) {
  std::vector<std::vector<NodeId>> users(graph.size());
  for (NodeId id = 0; id < graph.size(); ++id) {
    const Node& n = graph[id];
    for (int k = 0; k < n.num_args; ++k) {
      // An op such as Select(c, a, a) names one operand twice; list the user once.
      std::vector<NodeId>& u = users[n.arg(k)];
      if (u.empty() || u.back() != id) u.push_back(id);
    }
  }
  return users;
}

std::vector<LoopContext> loop_chain(const Program& program, NodeId node) {
  std::vector<LoopContext> chain;
  LoopContext c = program.graph[node].loop;
  while (c.loop >= 0 && static_cast<size_t>(c.loop) < program.loops.size()) {
    chain.push_back(c);
    const LoopInfo& info = program.loops[static_cast<size_t>(c.loop)];
    c = LoopContext{info.parent, info.parent_iteration};
  }
  return chain;
}

bool node_in_loop(const Program& program, NodeId node, int loop, int* iteration) {
  LoopContext c = program.graph[node].loop;
  // Loop nests are shallow; walking the parent links is cheaper than caching.
  while (c.loop >= 0 && static_cast<size_t>(c.loop) < program.loops.size()) {
    if (c.loop == loop) {
      if (iteration) *iteration = c.iteration;
      return true;
    }
    const LoopInfo& info = program.loops[static_cast<size_t>(c.loop)];
    c = LoopContext{info.parent, info.parent_iteration};
  }
  return false;
}

}  // namespace st
