#include "compiler/passes/emulate_branches.h"

namespace st {

PassOutcome emulate_branches(Program& program) {
  Graph& g = program.graph;
  GraphBuilder b(g);
  // A select must not be folded away if v happens to be constant: its value still differs
  // from 0 where the guard holds.
  b.fold_constants = false;
  size_t wrapped = 0;
  for (NodeId& id : program.trace) {
    const Node n = g[id];  // copy: make() may grow the node array
    if (n.guard == kNoNode || n.guard >= g.size()) continue;
    const Node& guard = g[n.guard];
    if (guard.op == Op::Const && guard.imm != 0) continue;  // always taken
    b.loc = n.loc;
    b.name = g.strings[n.name];
    b.loop = n.loop;
    b.blackbox = -1;
    b.guard = kNoNode;
    NodeId zero;
    switch (n.type) {
      case Type::F32: zero = b.constant_f32(0.0f); break;
      case Type::I32: zero = b.constant_i32(0); break;
      case Type::U32: zero = b.constant_u32(0); break;
      case Type::Bool: zero = b.constant_bool(false); break;
      default: continue;
    }
    id = b.make(Op::Select, n.type, {n.guard, id, zero});
    ++wrapped;
  }
  PassOutcome out;
  out.note = std::to_string(wrapped) + " channels zeroed where their branch or iteration was not executed";
  return out;
}

}  // namespace st
