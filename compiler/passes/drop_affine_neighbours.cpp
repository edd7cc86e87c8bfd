#include "compiler/passes/drop_affine_neighbours.h"

#include <unordered_set>

namespace st {
namespace {

// The non-constant operand if `n` is an affine step of it, else kNoNode.
NodeId affine_source(const Graph& g, const Node& n) {
  auto is_const = [&](int k) { return g[n.arg(k)].op == Op::Const; };
  if (n.type != Type::F32 && n.type != Type::I32 && n.type != Type::U32) return kNoNode;
  switch (n.op) {
    case Op::Neg:
      return n.arg(0);
    case Op::Add: case Op::Sub: case Op::Mul:
      if (is_const(0) && !is_const(1)) return n.arg(1);
      if (is_const(1) && !is_const(0)) return n.arg(0);
      return kNoNode;
    case Op::Div:
      if (is_const(1) && !is_const(0)) {
        // Dividing by zero is not an affine map.
        const uint32_t bits = g[n.arg(1)].imm & 0x7fffffffu;
        if (n.type == Type::F32 ? bits != 0 : g[n.arg(1)].imm != 0) return n.arg(0);
      }
      return kNoNode;
    default:
      return kNoNode;
  }
}

}  // namespace

PassOutcome drop_affine_neighbours(Program& program) {
  const Graph& g = program.graph;
  std::vector<bool> traced(g.size(), false);
  for (NodeId id : program.trace) traced[id] = true;
  // covered[id]: id's value is an affine image of some traced node. Operands precede
  // users, so one sweep in node order settles chains.
  std::vector<bool> covered(g.size(), false);
  for (NodeId id = 0; id < g.size(); ++id) {
    const NodeId src = affine_source(g, g[id]);
    if (src != kNoNode && (traced[src] || covered[src])) covered[id] = true;
  }
  PassOutcome out;
  out.removed = filter_trace(program, [&](NodeId id) { return !covered[id]; });
  return out;
}

}  // namespace st
