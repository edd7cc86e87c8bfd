#include "apps/lib/simplify/cost_model.h"

#include "compiler/dce.h"

namespace st {

double op_weight(Op op) {
  switch (op) {
    case Op::Const:
    case Op::Input:
      return 0;
    case Op::Div:
    case Op::Mod:
    case Op::Sqrt:
    case Op::InverseSqrt:
      return 4;
    case Op::Exp:
    case Op::Exp2:
    case Op::Log:
    case Op::Log2:
      return 8;
    case Op::Sin:
    case Op::Cos:
    case Op::Tan:
      return 12;
    case Op::Pow:
    case Op::Asin:
    case Op::Acos:
    case Op::Atan:
    case Op::Atan2:
    case Op::Sinh:
    case Op::Cosh:
    case Op::Tanh:
    case Op::Asinh:
    case Op::Acosh:
    case Op::Atanh:
      return 16;
    case Op::Texture:
      return 24;
    default:
      return 1;
  }
}

double live_cost(const Program& program) {
  double cost = 0;
  for (const Node& n : program.graph.nodes) cost += op_weight(n.op);
  return cost;
}

double estimated_cost(const Program& program) {
  Program live = program;
  eliminate_dead_nodes(live);
  return live_cost(live);
}

std::vector<double> dominated_costs(const Program& program) {
  const Graph& g = program.graph;
  const size_t n = g.size();
  // Post-dominators of a DAG whose users come after their operands: walking backwards, a
  // node's immediate post-dominator is the nearest common ancestor of its users' in the
  // tree built so far. kRoot stands for "an output, a guard or a loop mask": a node read as
  // one of those is dominated by nothing (DCE keeps it for reasons the edit cannot remove).
  constexpr NodeId kRoot = kNoNode - 1;
  std::vector<std::vector<NodeId>> users(n);
  std::vector<char> rooted(n, 0), live(n, 0);
  for (const Output& o : program.outputs)
    for (NodeId c : o.components)
      if (c < n) rooted[c] = live[c] = 1;
  for (const LoopInfo& l : program.loops)
    for (NodeId a : l.active)
      if (a < n) rooted[a] = 1;
  for (NodeId id = 0; id < n; ++id) {
    const Node& node = g[id];
    for (int i = 0; i < node.num_args; ++i) users[node.arg(i)].push_back(id);
    if (node.guard < n) rooted[node.guard] = 1;
  }
  for (NodeId id = NodeId(n); id-- > 0;)
    for (NodeId u : users[id]) live[id] |= live[u];

  std::vector<NodeId> idom(n, kRoot);
  std::vector<uint32_t> depth(n, 0);
  auto depth_of = [&](NodeId v) { return v == kRoot ? 0u : depth[v]; };
  // Bounds the climbing of one common-ancestor search; a node past it is left to the root,
  // which only makes its subtree (and the estimate) smaller.
  constexpr int kClimbBudget = 4096;
  for (NodeId id = NodeId(n); id-- > 0;) {
    if (!live[id]) continue;
    NodeId dom = kNoNode;
    if (!rooted[id]) {
      for (NodeId u : users[id]) {
        if (!live[u]) continue;
        if (dom == kNoNode) {
          dom = u;
          continue;
        }
        NodeId a = dom, b = u;
        int budget = kClimbBudget;
        while (a != b && budget-- > 0) {
          if (depth_of(a) >= depth_of(b)) a = idom[a];
          else b = idom[b];
        }
        dom = a == b ? a : kRoot;
        if (dom == kRoot) break;
      }
    }
    idom[id] = dom == kNoNode ? kRoot : dom;
    depth[id] = depth_of(idom[id]) + 1;
  }
  std::vector<double> cost(n, 0);
  for (NodeId id = 0; id < n; ++id) {
    if (!live[id]) continue;
    cost[id] += op_weight(g[id].op);
    if (idom[id] != kRoot) cost[idom[id]] += cost[id];
  }
  return cost;
}

}  // namespace st
