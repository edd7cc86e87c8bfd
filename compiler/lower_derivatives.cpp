// dFdx, dFdy and fwidth. A GPU runs a fragment shader on 2x2 quads of pixels and takes a
// derivative as the difference of a value between two pixels of the quad; Mesa's llvmpipe
// takes the difference along the pixel's own row (dFdx) or column (dFdy). shadetrace
// evaluates each pixel on its own, so the value at the quad neighbour is computed here, in
// the graph: the subgraph of the operand again, with fragCoord moved by one pixel towards the
// neighbour (the same sub-pixel jitter, as if the quad moved rigidly). Everything the operand
// depends on is then ordinary nodes: the interpreter, the executor and the trace see no new
// operation, only the quad parity input that says which neighbour it is.
#include <string>
#include <unordered_map>
#include <vector>

#include "compiler/lowering.h"

namespace st {

NodeId Lowerer::quad_parity(int axis) {
  const std::string key = "quadParity#" + std::to_string(axis);
  auto it = input_slots_.find(key);
  uint32_t index;
  if (it == input_slots_.end()) {
    index = uint32_t(program_.inputs.size());
    InputSlot slot;
    slot.name = "quadParity";
    slot.component = axis;
    slot.kind = InputKind::QuadParity;
    slot.type = Type::F32;
    program_.inputs.push_back(slot);
    input_slots_[key] = int(index);
  } else {
    index = uint32_t(it->second);
  }
  // Like every input: of no branch, loop or black box.
  const NodeId saved_guard = builder_.guard;
  const LoopContext saved_loop = builder_.loop;
  const int32_t saved_bb = builder_.blackbox;
  const std::string saved_name = builder_.name;
  builder_.guard = kNoNode;
  builder_.loop = {};
  builder_.blackbox = -1;
  builder_.name = axis == 0 ? "quadParity.x" : "quadParity.y";
  const NodeId n = builder_.input(index, Type::F32);
  g()[n].guard = kNoNode;
  builder_.guard = saved_guard;
  builder_.loop = saved_loop;
  builder_.blackbox = saved_bb;
  builder_.name = saved_name;
  return n;
}

// root as the neighbour computes it: every node on a path from fragCoord's `axis` component
// to root again, with that component plus `step` (+1 or -1 pixels). Iterative (unrolled loops
// make deep graphs). A per-pixel input of the renderer (a ray, a hit) cannot be moved to the
// neighbour: its name is left in per_pixel_input.
NodeId Lowerer::at_neighbour(NodeId root, int axis, NodeId step, std::unordered_map<NodeId, NodeId>& memo,
                             std::string& per_pixel_input) {
  std::vector<std::pair<NodeId, bool>> stack{{root, false}};
  while (!stack.empty()) {
    auto [n, expanded] = stack.back();
    stack.pop_back();
    if (memo.count(n)) continue;
    const Node node = g()[n];  // a copy: mk() below may grow the graph
    if (node.op == Op::Const) {
      memo[n] = n;
      continue;
    }
    if (node.op == Op::Input) {
      const InputSlot& slot = program_.inputs[node.imm];
      if (slot.kind == InputKind::FragCoord && slot.component == axis) memo[n] = mk(Op::Add, Type::F32, {n, step});
      else memo[n] = n;
      if (slot.kind == InputKind::PerPixel && per_pixel_input.empty()) per_pixel_input = slot.name;
      continue;
    }
    if (!expanded) {
      stack.push_back({n, true});
      for (int i = 0; i < node.num_args; ++i)
        if (!memo.count(node.arg(i))) stack.push_back({node.arg(i), false});
      continue;
    }
    NodeId a[3] = {kNoNode, kNoNode, kNoNode};
    bool changed = false;
    for (int i = 0; i < node.num_args; ++i) {
      a[i] = memo.at(node.arg(i));
      changed |= a[i] != node.arg(i);
    }
    if (!changed) {
      memo[n] = n;
      continue;
    }
    switch (node.num_args) {
      case 1: memo[n] = mk(node.op, node.type, {a[0]}, node.imm); break;
      case 2: memo[n] = mk(node.op, node.type, {a[0], a[1]}, node.imm); break;
      default: memo[n] = mk(node.op, node.type, {a[0], a[1], a[2]}, node.imm); break;
    }
  }
  return memo.at(root);
}

RValue Lowerer::derivative(const std::string& name, const RValue& arg, SourceLoc loc) {
  at(loc);
  const bool want_x = name != "dFdy", want_y = name != "dFdx";
  std::string per_pixel_input;
  // d/d(axis) of every component: towards the other pixel of the quad along that axis,
  // signed so that the difference is always (higher pixel) - (lower pixel).
  auto along = [&](int axis) {
    const NodeId odd = mk(Op::Gt, Type::Bool, {quad_parity(axis), cf(0.5f)});
    const NodeId step = mk(Op::Select, Type::F32, {odd, cf(-1.0f), cf(1.0f)});
    std::unordered_map<NodeId, NodeId> memo;
    std::vector<NodeId> d;
    for (NodeId v : arg.s) {
      const NodeId there = at_neighbour(v, axis, step, memo, per_pixel_input);
      d.push_back(mk(Op::Select, Type::F32, {odd, mk(Op::Sub, Type::F32, {v, there}), mk(Op::Sub, Type::F32, {there, v})}));
    }
    return d;
  };
  const std::vector<NodeId> dx = want_x ? along(0) : std::vector<NodeId>{};
  const std::vector<NodeId> dy = want_y ? along(1) : std::vector<NodeId>{};
  if (!per_pixel_input.empty()) {
    diags_.error(loc, "'" + name + "' of a value that depends on '" + per_pixel_input +
                          "' is not supported: the renderer computes it for each pixel, and its value at the "
                          "neighbouring pixel is not known to the shader");
    return error_value();
  }
  RValue r{arg.type, {}};
  for (size_t k = 0; k < arg.s.size(); ++k) {
    if (name == "dFdx") r.s.push_back(dx[k]);
    else if (name == "dFdy") r.s.push_back(dy[k]);
    else r.s.push_back(mk(Op::Add, Type::F32, {mk(Op::Abs, Type::F32, {dx[k]}), mk(Op::Abs, Type::F32, {dy[k]})}));
  }
  return r;
}

}  // namespace st
