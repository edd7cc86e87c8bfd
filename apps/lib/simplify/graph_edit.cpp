#include "apps/lib/simplify/graph_edit.h"

#include <algorithm>
#include <bit>
#include <map>
#include <stdexcept>
#include <tuple>

#include "compiler/dce.h"

namespace st {

double Polynomial::evaluate(std::span<const double> x) const {
  double sum = 0;
  for (size_t k = 0; k < terms.size(); ++k) {
    double t = coefficients[k];
    for (size_t j = 0; j < terms[k].size(); ++j)
      for (int e = 0; e < terms[k][j]; ++e) t *= (x[j] - offset[j]) * scale[j];
    sum += t;
  }
  return sum;
}

std::vector<std::vector<uint8_t>> Polynomial::all_terms(size_t count, int degree) {
  std::vector<std::vector<uint8_t>> terms{std::vector<uint8_t>(count, 0)};
  // Terms of degree d are those of degree d-1 times one variable at or after the last one
  // they use, so each monomial is made once, in graded order.
  std::vector<std::pair<std::vector<uint8_t>, size_t>> frontier{{terms[0], 0}};
  for (int d = 1; d <= degree; ++d) {
    std::vector<std::pair<std::vector<uint8_t>, size_t>> next;
    for (const auto& [t, first] : frontier)
      for (size_t j = first; j < count; ++j) {
        std::vector<uint8_t> u = t;
        ++u[j];
        terms.push_back(u);
        next.emplace_back(std::move(u), j);
      }
    frontier = std::move(next);
  }
  return terms;
}

namespace {

class Rebuilder {
 public:
  explicit Rebuilder(std::vector<Node>& out) : out_(out) {}

  NodeId push(Node n) {
    out_.push_back(n);
    return NodeId(out_.size() - 1);
  }
  // New nodes take the replaced node's place: its location, name, loop and guard.
  void start(const Node& replaced, NodeId guard) {
    base_ = replaced;
    base_.num_args = 0;
    base_.args = {kNoNode, kNoNode, kNoNode};
    base_.imm = 0;
    base_.type = Type::F32;
    base_.guard = guard;
  }
  NodeId constant(float v) {
    Node n = base_;
    n.op = Op::Const;
    n.imm = std::bit_cast<uint32_t>(v);
    return push(n);
  }
  NodeId input(uint32_t slot) {
    Node n = base_;
    n.op = Op::Input;
    n.imm = slot;
    return push(n);
  }
  NodeId binary(Op op, NodeId a, NodeId b) {
    Node n = base_;
    n.op = op;
    n.num_args = 2;
    n.args = {a, b, kNoNode};
    return push(n);
  }
  NodeId polynomial(const Polynomial& p) {
    std::vector<NodeId> x;
    for (size_t j = 0; j < p.inputs.size(); ++j)
      x.push_back(binary(Op::Mul, binary(Op::Sub, input(p.inputs[j]), constant(float(p.offset[j]))),
                         constant(float(p.scale[j]))));
    std::map<std::pair<size_t, int>, NodeId> powers;  // (variable, exponent) -> node
    auto power = [&](size_t j, int e) {
      auto [it, fresh] = powers.try_emplace({j, e}, kNoNode);
      if (fresh) it->second = e == 1 ? x[j] : binary(Op::Mul, powers.at({j, e - 1}), x[j]);
      return it->second;
    };
    NodeId sum = kNoNode;
    for (size_t k = 0; k < p.terms.size(); ++k) {
      NodeId term = constant(float(p.coefficients[k]));
      for (size_t j = 0; j < p.terms[k].size(); ++j) {
        for (int e = 1; e < p.terms[k][j]; ++e) power(j, e);
        if (p.terms[k][j]) term = binary(Op::Mul, term, power(j, p.terms[k][j]));
      }
      sum = sum == kNoNode ? term : binary(Op::Add, sum, term);
    }
    return sum == kNoNode ? constant(0) : sum;
  }

 private:
  std::vector<Node>& out_;
  Node base_;
};

}  // namespace

Program apply_edits(const Program& original, std::span<const Edit> edits) {
  const Graph& g = original.graph;
  const size_t n = g.size();
  std::vector<const Replacement*> replaced(n, nullptr);
  for (const Edit& e : edits) {
    for (const Replacement& r : e.replacements) {
      if (r.node >= n) throw std::invalid_argument("edit '" + e.label + "': node outside the graph");
      const bool reads = r.kind == Replacement::Kind::Alias || r.kind == Replacement::Kind::Extrapolate;
      if (reads && (r.source >= r.node || (r.kind == Replacement::Kind::Extrapolate && r.before >= r.node)))
        throw std::invalid_argument("edit '" + e.label + "': a replacement must read earlier nodes");
      if (r.kind != Replacement::Kind::Alias && g[r.node].type != Type::F32)
        throw std::invalid_argument("edit '" + e.label + "': only float values take a constant or fitted replacement");
      for (uint32_t slot : r.polynomial.inputs)
        if (slot >= original.inputs.size() || original.inputs[slot].type != Type::F32)
          throw std::invalid_argument("edit '" + e.label + "': a surrogate reads a float input of the program");
      replaced[r.node] = &r;
    }
    for (const auto& [loop, iterations] : e.loop_limits)
      if (loop < 0 || size_t(loop) >= original.loops.size() || iterations < 0)
        throw std::invalid_argument("edit '" + e.label + "': no such loop");
  }

  Program p = original;
  std::vector<Node> nodes;
  nodes.reserve(n);
  Rebuilder build(nodes);
  std::vector<NodeId> remap(n, kNoNode);
  auto re = [&](NodeId id) { return id < n ? remap[id] : kNoNode; };
  for (NodeId id = 0; id < n; ++id) {
    const Node& src = g[id];
    const Replacement* r = replaced[id];
    if (!r) {
      Node node = src;
      for (int i = 0; i < node.num_args; ++i) node.args[size_t(i)] = re(node.arg(i));
      node.guard = re(node.guard);
      remap[id] = build.push(node);
      continue;
    }
    build.start(src, re(src.guard));
    switch (r->kind) {
      case Replacement::Kind::Constant: remap[id] = build.constant(r->value); break;
      case Replacement::Kind::Polynomial: remap[id] = build.polynomial(r->polynomial); break;
      case Replacement::Kind::Alias: remap[id] = re(r->source); break;
      case Replacement::Kind::Extrapolate: {
        const NodeId before = re(r->before);
        const NodeId added = build.binary(Op::Sub, re(r->source), before);
        remap[id] = build.binary(Op::Add, before, build.binary(Op::Mul, added, build.constant(r->scale)));
        break;
      }
    }
  }
  p.graph.nodes = std::move(nodes);

  for (const Edit& e : edits)
    for (const auto& [loop, iterations] : e.loop_limits) {
      LoopInfo& l = p.loops[size_t(loop)];
      if (iterations >= l.iterations) continue;
      l.iterations = iterations;
      l.active.resize(size_t(iterations));
      for (CarriedValue& cv : l.carried) cv.after.resize(std::min(cv.after.size(), size_t(iterations)));
    }
  p.trace.clear();
  for_each_held_id(p, [&](NodeId& id) { id = re(id); });
  eliminate_dead_nodes(p);
  return p;
}

std::vector<LoopGroup> loop_groups(const Program& program) {
  std::map<std::tuple<uint32_t, uint32_t, uint32_t>, size_t> index;
  std::vector<LoopGroup> groups;
  for (size_t l = 0; l < program.loops.size(); ++l) {
    const LoopInfo& info = program.loops[l];
    auto [it, fresh] = index.try_emplace({info.loc.file, info.loc.line, info.loc.col}, groups.size());
    if (fresh) groups.push_back(LoopGroup{info.loc, {}, 0});
    LoopGroup& group = groups[it->second];
    group.loops.push_back(int32_t(l));
    group.iterations = std::max(group.iterations, info.iterations);
  }
  return groups;
}

std::vector<CarriedCut> carried_cuts(const Program& program, const LoopGroup& group, int iterations) {
  std::vector<CarriedCut> cuts;
  for (int32_t l : group.loops) {
    const LoopInfo& info = program.loops[size_t(l)];
    if (iterations >= info.iterations) continue;
    for (const CarriedValue& cv : info.carried) {
      if (cv.after.empty() || cv.after.back() == kNoNode) continue;
      const NodeId kept = iterations == 0 ? cv.before : cv.after[size_t(iterations) - 1];
      if (kept == kNoNode || kept == cv.after.back()) continue;
      cuts.push_back({cv.after.back(), kept, cv.before});
    }
  }
  return cuts;
}

Edit truncate_loop(const Program& program, const LoopGroup& group, int iterations, std::span<const float> scales) {
  const std::vector<CarriedCut> cuts = carried_cuts(program, group, iterations);
  if (!scales.empty() && scales.size() != cuts.size())
    throw std::invalid_argument("truncate_loop: one scale per carried value");
  Edit e;
  e.label = "loop at line " + std::to_string(group.loc.line) + ": " + std::to_string(group.iterations) + " -> " +
            std::to_string(iterations) + " iterations" + (scales.empty() ? "" : ", extrapolated");
  for (size_t i = 0; i < cuts.size(); ++i) {
    Replacement r;
    r.node = cuts[i].final_value;
    r.source = cuts[i].kept_value;
    r.kind = Replacement::Kind::Alias;
    if (!scales.empty() && program.graph[r.node].type == Type::F32 && cuts[i].before != kNoNode && scales[i] != 1.0f) {
      r.kind = Replacement::Kind::Extrapolate;
      r.before = cuts[i].before;
      r.scale = scales[i];
    }
    e.replacements.push_back(r);
  }
  for (int32_t l : group.loops) e.loop_limits.emplace_back(l, iterations);
  return e;
}

}  // namespace st
