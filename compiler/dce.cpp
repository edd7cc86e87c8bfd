#include "compiler/dce.h"

#include <algorithm>

namespace st {

void eliminate_dead_nodes(Program& p) {
  Graph& g = p.graph;
  const size_t n = g.size();
  std::vector<char> alive(n, 0);
  std::vector<NodeId> stack;
  auto mark = [&](NodeId id) {
    if (id != kNoNode && id < n && !alive[id]) {
      alive[id] = 1;
      stack.push_back(id);
    }
  };
  auto flood = [&]() {
    while (!stack.empty()) {
      NodeId id = stack.back();
      stack.pop_back();
      const Node& node = g[id];
      for (int i = 0; i < node.num_args; ++i) mark(node.arg(i));
      mark(node.guard);
    }
  };
  for (const Output& o : p.outputs)
    for (NodeId c : o.components) mark(c);
  flood();
  // A loop with any live node keeps its active masks (and so does every enclosing loop).
  std::vector<char> loop_live(p.loops.size(), 0);
  bool changed = true;
  while (changed) {
    changed = false;
    for (NodeId id = 0; id < n; ++id) {
      if (!alive[id]) continue;
      for (int l = g[id].loop.loop; l >= 0 && !loop_live[size_t(l)]; l = p.loops[size_t(l)].parent) {
        loop_live[size_t(l)] = 1;
        changed = true;
      }
    }
    for (size_t l = 0; l < p.loops.size(); ++l)
      if (loop_live[l])
        for (NodeId a : p.loops[l].active) mark(a);
    flood();
  }

  // A loop's output variables (paper Appendix A, Definition 3): those whose final value is
  // read after the loop, by an output or by a live node outside the loop. A read later in
  // the last iteration (err = d / t after d's update) does not make d an output.
  auto inside = [&](int32_t context, int32_t loop) {
    for (int32_t l = context; l >= 0; l = p.loops[size_t(l)].parent)
      if (l == loop) return true;
    return false;
  };
  std::vector<char> is_final(n, 0);
  for (const LoopInfo& l : p.loops)
    for (const CarriedValue& cv : l.carried)
      if (!cv.after.empty() && cv.after.back() < n) is_final[cv.after.back()] = 1;
  // The innermost loop context of each live reader of a final value.
  std::vector<std::vector<int32_t>> reader_loops(n);
  for (const Output& o : p.outputs)
    for (NodeId c : o.components)
      if (c < n && is_final[c]) reader_loops[c].push_back(-1);
  for (NodeId id = 0; id < n; ++id) {
    if (!alive[id]) continue;
    const Node& node = g[id];
    for (int i = 0; i < node.num_args; ++i)
      if (is_final[node.arg(i)]) reader_loops[node.arg(i)].push_back(node.loop.loop);
    if (node.guard != kNoNode && node.guard < n && is_final[node.guard]) reader_loops[node.guard].push_back(node.loop.loop);
  }
  auto read_after = [&](NodeId final_value, int32_t loop) {
    for (int32_t context : reader_loops[final_value])
      if (!inside(context, loop)) return true;
    return false;
  };

  std::vector<NodeId> remap(n, kNoNode);
  std::vector<Node> nodes;
  nodes.reserve(n);
  for (NodeId id = 0; id < n; ++id) {
    if (!alive[id]) continue;
    remap[id] = NodeId(nodes.size());
    Node node = g[id];
    for (int i = 0; i < node.num_args; ++i) node.args[size_t(i)] = remap[node.arg(i)];
    if (node.guard != kNoNode) node.guard = remap[node.guard];
    nodes.push_back(node);
  }
  auto re = [&](NodeId id) { return id == kNoNode || id >= n ? kNoNode : remap[id]; };

  for (Output& o : p.outputs)
    for (NodeId& c : o.components) c = re(c);
  for (size_t li = 0; li < p.loops.size(); ++li) {
    LoopInfo& l = p.loops[li];
    for (NodeId& a : l.active) a = re(a);
    for (CarriedValue& cv : l.carried) {
      cv.used_after_loop = !cv.after.empty() && cv.after.back() < n && alive[cv.after.back()] &&
                           read_after(cv.after.back(), int32_t(li));
      cv.before = re(cv.before);
      for (NodeId& a : cv.after) a = re(a);
    }
  }
  for (BlackBoxCall& b : p.blackbox_calls)
    for (NodeId& r : b.returns) r = re(r);
  std::vector<NodeId> precise;
  for (NodeId v : p.precise_values)
    if (re(v) != kNoNode) precise.push_back(re(v));
  p.precise_values = std::move(precise);

  // Inputs: keep the slots still read, in their original order.
  std::vector<int> input_remap(p.inputs.size(), -1);
  std::vector<char> input_used(p.inputs.size(), 0);
  for (const Node& node : nodes)
    if (node.op == Op::Input && node.imm < p.inputs.size()) input_used[node.imm] = 1;
  std::vector<InputSlot> inputs;
  for (size_t i = 0; i < p.inputs.size(); ++i)
    if (input_used[i]) {
      input_remap[i] = int(inputs.size());
      inputs.push_back(p.inputs[i]);
    }
  for (Node& node : nodes)
    if (node.op == Op::Input) node.imm = uint32_t(input_remap[node.imm]);
  p.inputs = std::move(inputs);

  g.nodes = std::move(nodes);
  p.trace.clear();
  p.textures_used.clear();
  for (NodeId id = 0; id < g.size(); ++id) {
    if (g[id].op != Op::Const) p.trace.push_back(id);
    if (g[id].op == Op::Texture) {
      int ch = texture_channel(g[id].imm);
      if (std::find(p.textures_used.begin(), p.textures_used.end(), ch) == p.textures_used.end())
        p.textures_used.push_back(ch);
    }
  }
  std::sort(p.textures_used.begin(), p.textures_used.end());
}

}  // namespace st
