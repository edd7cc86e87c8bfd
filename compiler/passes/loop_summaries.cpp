#include "compiler/passes/loop_summaries.h"

#include <bit>

namespace st {
namespace {

bool is_plain(const LoopInfo& l) { return l.trace_class != LoopClassOverride::Iterative; }

// A plain loop with no plain loop around it, and not inside an earlier iteration of an
// iterative loop (those iterations are not traced at all).
bool is_outermost_plain(const Program& p, size_t loop) {
  if (!is_plain(p.loops[loop])) return false;
  LoopContext c{p.loops[loop].parent, p.loops[loop].parent_iteration};
  while (c.loop >= 0 && static_cast<size_t>(c.loop) < p.loops.size()) {
    const LoopInfo& outer = p.loops[static_cast<size_t>(c.loop)];
    if (is_plain(outer)) return false;
    if (c.iteration != outer.iterations - 1) return false;
    c = LoopContext{outer.parent, outer.parent_iteration};
  }
  return true;
}

bool inside_plain_loop(const Program& p, NodeId id) {
  LoopContext c = p.graph[id].loop;
  while (c.loop >= 0 && static_cast<size_t>(c.loop) < p.loops.size()) {
    const LoopInfo& info = p.loops[static_cast<size_t>(c.loop)];
    if (is_plain(info)) return true;
    c = LoopContext{info.parent, info.parent_iteration};
  }
  return false;
}

}  // namespace

PassOutcome summarise_loops(Program& program) {
  Graph& g = program.graph;
  const size_t removed = filter_trace(program, [&](NodeId id) { return !inside_plain_loop(program, id); });

  GraphBuilder b(g);
  size_t summarised_loops = 0, added = 0;
  for (size_t l = 0; l < program.loops.size(); ++l) {
    if (!is_outermost_plain(program, l)) continue;
    const LoopInfo& loop = program.loops[l];
    b.loc = loop.loc;
    b.loop = LoopContext{loop.parent, loop.parent_iteration};
    b.blackbox = -1;
    b.guard = kNoNode;
    bool any = false;
    for (const CarriedValue& x : loop.carried) {
      // Lowering leaves after[i] = kNoNode where the variable kept its previous value.
      std::vector<NodeId> values;
      NodeId prev = x.before < g.size() ? x.before : kNoNode;
      for (NodeId a : x.after) {
        prev = a < g.size() ? a : prev;
        if (prev != kNoNode) values.push_back(prev);
      }
      if (values.empty()) continue;
      bool constant = true;
      for (NodeId a : values) constant = constant && g[a].op == Op::Const;
      if (constant) continue;
      auto as_float = [&](NodeId a) { return g[a].type == Type::F32 ? a : b.make(Op::Convert, Type::F32, {a}); };
      const NodeId inv_n = b.constant_f32(1.0f / static_cast<float>(values.size()));
      b.name = "mean(" + x.name + ")";
      NodeId sum = kNoNode, sum_sq = kNoNode;
      for (NodeId a : values) {
        const NodeId v = as_float(a);
        const NodeId sq = b.make(Op::Mul, Type::F32, {v, v});
        sum = sum == kNoNode ? v : b.make(Op::Add, Type::F32, {sum, v});
        sum_sq = sum_sq == kNoNode ? sq : b.make(Op::Add, Type::F32, {sum_sq, sq});
      }
      const NodeId mean = b.make(Op::Mul, Type::F32, {sum, inv_n});
      b.name = "var(" + x.name + ")";
      const NodeId mean_sq = b.make(Op::Mul, Type::F32, {sum_sq, inv_n});
      const NodeId var = b.make(Op::Max, Type::F32,
                                {b.make(Op::Sub, Type::F32, {mean_sq, b.make(Op::Mul, Type::F32, {mean, mean})}),
                                 b.constant_f32(0.0f)});
      program.trace.push_back(mean);
      program.trace.push_back(var);
      added += 2;
      any = true;
    }
    summarised_loops += any;
  }
  PassOutcome out;
  out.removed = removed > added ? removed - added : 0;
  out.note = std::to_string(summarised_loops) + " loops summarised by " + std::to_string(added) + " mean/variance channels";
  return out;
}

}  // namespace st
