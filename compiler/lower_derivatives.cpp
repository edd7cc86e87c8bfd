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
  return input_leaf("quadParity", axis, InputKind::QuadParity, Type::F32, axis == 0 ? "quadParity.x" : "quadParity.y");
}

// root as the neighbour computes it: every node on a path from fragCoord's `axis` component
// to root again, with that component plus `step` (+1 or -1 pixels, the same node for every
// call along one axis) and the quad parity along the axis flipped. The neighbour's neighbour
// is the pixel itself: a moved fragCoord moves back to the original node, so a derivative
// of a derivative along the same axis finds the same pair of pixels (and is 0, as on a GPU)
// instead of copying the graph again. The memo lives as long as the lowering: a program that
// takes many derivatives copies each node at most once per axis. Iterative: unrolled loops
// make deep graphs. Also says which renderer input (a ray, a hit), if any, root depends on:
// that one cannot be moved to the neighbour.
Lowerer::Neighbour Lowerer::at_neighbour(NodeId root, int axis, NodeId step) {
  std::unordered_map<NodeId, Neighbour>& memo = neighbour_memo_[axis];
  std::vector<std::pair<NodeId, bool>> stack{{root, false}};
  while (!stack.empty()) {
    auto [n, expanded] = stack.back();
    stack.pop_back();
    if (memo.count(n)) continue;
    const Node node = g()[n];  // a copy: mk() below may grow the graph
    if (node.op == Op::Const) {
      memo[n] = {n, -1};
      continue;
    }
    if (node.op == Op::Input) {
      const InputSlot& slot = program_.inputs[node.imm];
      NodeId there = n;
      if (slot.component == axis && slot.kind == InputKind::FragCoord) {
        there = mk(Op::Add, Type::F32, {n, step});
        memo[there] = {n, -1};  // and back
      } else if (slot.component == axis && slot.kind == InputKind::QuadParity) {
        there = mk(Op::Sub, Type::F32, {cf(1.0f), n});
        memo[there] = {n, -1};
      }
      memo[n] = {there, slot.kind == InputKind::PerPixel ? int(node.imm) : -1};
      continue;
    }
    if (!expanded) {
      stack.push_back({n, true});
      for (int i = 0; i < node.num_args; ++i)
        if (!memo.count(node.arg(i))) stack.push_back({node.arg(i), false});
      continue;
    }
    NodeId a[3] = {kNoNode, kNoNode, kNoNode};
    int renderer_input = -1;
    bool changed = false;
    for (int i = 0; i < node.num_args; ++i) {
      const Neighbour& arg = memo.at(node.arg(i));
      a[i] = arg.there;
      changed |= a[i] != node.arg(i);
      if (renderer_input < 0) renderer_input = arg.renderer_input;
    }
    NodeId there = n;
    if (changed) {
      switch (node.num_args) {
        case 1: there = mk(node.op, node.type, {a[0]}, node.imm); break;
        case 2: there = mk(node.op, node.type, {a[0], a[1]}, node.imm); break;
        default: there = mk(node.op, node.type, {a[0], a[1], a[2]}, node.imm); break;
      }
    }
    memo[n] = {there, renderer_input};
  }
  return memo.at(root);
}

RValue Lowerer::derivative(const std::string& name, const RValue& arg, SourceLoc loc) {
  at(loc);
  const bool want_x = name != "dFdy", want_y = name != "dFdx";
  int renderer_input = -1;
  // d/d(axis) of every component: towards the other pixel of the quad along that axis,
  // signed so that the difference is always (higher pixel) - (lower pixel).
  auto along = [&](int axis) {
    const NodeId odd = mk(Op::Gt, Type::Bool, {quad_parity(axis), cf(0.5f)});
    const NodeId step = mk(Op::Select, Type::F32, {odd, cf(-1.0f), cf(1.0f)});
    std::vector<NodeId> d;
    for (NodeId v : arg.s) {
      const Neighbour there = at_neighbour(v, axis, step);
      if (renderer_input < 0) renderer_input = there.renderer_input;
      d.push_back(mk(Op::Select, Type::F32,
                     {odd, mk(Op::Sub, Type::F32, {v, there.there}), mk(Op::Sub, Type::F32, {there.there, v})}));
    }
    return d;
  };
  const std::vector<NodeId> dx = want_x ? along(0) : std::vector<NodeId>{};
  const std::vector<NodeId> dy = want_y ? along(1) : std::vector<NodeId>{};
  if (renderer_input >= 0) {
    diags_.error(loc, "'" + name + "' of a value that depends on '" + program_.inputs[size_t(renderer_input)].name +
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
