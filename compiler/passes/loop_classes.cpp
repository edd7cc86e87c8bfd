#include "compiler/passes/loop_classes.h"

#include <algorithm>
#include <unordered_set>

namespace st {
namespace {

// Strips break/continue/if masks: select(c, v, prev) and select(c, prev, v) become v.
NodeId strip_masks(const Graph& g, NodeId v, NodeId prev, bool* stripped = nullptr) {
  for (int depth = 0; depth < 16; ++depth) {
    const Node& n = g[v];
    if (n.op != Op::Select) break;
    if (n.arg(1) == prev) v = n.arg(2);
    else if (n.arg(2) == prev) v = n.arg(1);
    else break;
    if (stripped) *stripped = true;
  }
  return v;
}

// The carried values with gaps filled: lowering leaves after[i] = kNoNode where the
// variable is not written (or its value was dead), i.e. it keeps its previous value.
// Returns false when the variable has no recorded value at all.
// A missing value before the loop (or in the first iterations) was a constant that dead-code
// elimination removed; the first recorded value stands in for it.
bool filled_values(const Graph& g, const CarriedValue& x, CarriedValue& out) {
  NodeId first = x.before < g.size() ? x.before : kNoNode;
  for (size_t i = 0; first == kNoNode && i < x.after.size(); ++i)
    if (x.after[i] < g.size()) first = x.after[i];
  if (first == kNoNode) return false;
  out.name = x.name;
  out.before = first;
  out.used_after_loop = x.used_after_loop;
  out.after.resize(x.after.size());
  NodeId prev = first;
  for (size_t i = 0; i < x.after.size(); ++i) prev = out.after[i] = x.after[i] < g.size() ? x.after[i] : prev;
  return true;
}

// The values f that Y_n = select(cond, Y_{n-1}, f) is made of, after stripping masks.
// Equivalent forms: either select order, nested masks, none at all, and the boolean
// forms Y_{n-1} && f (= select(Y_{n-1}, f, Y_{n-1})) and Y_{n-1} || f, with && / ||
// chains flattened (go = go && a && b), and min(Y_{n-1}, f) / max(Y_{n-1}, f) (a select
// on Y_{n-1} < f). Empty when Y is unchanged.
std::vector<NodeId> update_roots(const Graph& g, NodeId v, NodeId prev, bool* masked) {
  v = strip_masks(g, v, prev, masked);
  if (v == prev) return {};
  const Node& n = g[v];
  // min(Y, f) = select(Y < f, Y, f); max likewise.
  if ((n.op == Op::Min || n.op == Op::Max) && (n.arg(0) == prev || n.arg(1) == prev)) {
    *masked = true;
    return {n.arg(0) == prev ? n.arg(1) : n.arg(0)};
  }
  if ((n.op == Op::And || n.op == Op::Or) && n.type == Type::Bool) {
    std::vector<NodeId> leaves, stack{v};
    while (!stack.empty() && leaves.size() < 64) {
      const NodeId m = stack.back();
      stack.pop_back();
      if (m != prev && g[m].op == n.op && g[m].type == Type::Bool) stack.push_back(g[m].arg(0)), stack.push_back(g[m].arg(1));
      else leaves.push_back(m);
    }
    if (stack.empty() && std::find(leaves.begin(), leaves.end(), prev) != leaves.end()) {
      std::erase(leaves, prev);
      *masked = true;
      return leaves;
    }
  }
  return {v};
}

NodeId value_before(const CarriedValue& x, size_t i) { return i == 0 ? x.before : x.after[i - 1]; }

bool all_constant(const Graph& g, const CarriedValue& x) {
  if (x.before != kNoNode && g[x.before].op != Op::Const) return false;
  for (NodeId a : x.after)
    if (g[a].op != Op::Const) return false;
  return true;
}

enum class Update { NotAdditive, Unchanged, Added };

// Is v an additive update of prev? Masks and branches are selects: every side must be
// prev itself or prev plus something (select(c, X+Z1, X+Z2) = X + select(c, Z1, Z2)).
// A Const operand that "updates" a Const prev is a folded step: counted as unchanged.
Update additive_update(const Graph& g, NodeId v, NodeId prev, int depth = 0) {
  if (v == prev) return Update::Unchanged;
  const Node& n = g[v];
  if (n.op == Op::Add && (n.arg(0) == prev || n.arg(1) == prev)) return Update::Added;
  if (n.op == Op::Sub && n.arg(0) == prev) return Update::Added;
  // Several updates in one iteration (t += a; if (c) t += b;): X' + Z where X' is itself
  // an additive update of X.
  if (depth < 16 && (n.op == Op::Add || n.op == Op::Sub)) {
    if (additive_update(g, n.arg(0), prev, depth + 1) != Update::NotAdditive) return Update::Added;
    if (n.op == Op::Add && additive_update(g, n.arg(1), prev, depth + 1) != Update::NotAdditive) return Update::Added;
  }
  if (n.op == Op::Const && g[prev].op == Op::Const) return Update::Unchanged;  // folded constant step
  if (n.op == Op::Select && depth < 16) {
    const Update a = additive_update(g, n.arg(1), prev, depth + 1), b = additive_update(g, n.arg(2), prev, depth + 1);
    if (a == Update::NotAdditive || b == Update::NotAdditive) return Update::NotAdditive;
    return a == Update::Added || b == Update::Added ? Update::Added : Update::Unchanged;
  }
  return Update::NotAdditive;
}

bool is_additive(const Graph& g, const CarriedValue& x) {
  if (x.before == kNoNode || x.after.empty()) return false;
  bool updated = false;
  for (size_t i = 0; i < x.after.size(); ++i) {
    const Update u = additive_update(g, x.after[i], value_before(x, i));
    if (u == Update::NotAdditive) return false;
    updated = updated || u == Update::Added;
  }
  return updated;
}

class DependenceChecker {
 public:
  DependenceChecker(const Program& p, int loop, const std::vector<CarriedValue>& carried,
                    const std::vector<LoopVariableKind>& kinds)
      : p_(p), loop_(loop), carried_(carried), kinds_(kinds), parametric_(kinds.size(), false) {}

  // A dependent variable updated without any mask is a function of the additive variables
  // alone (a "parametric form", §3.2), so others may read it like one.
  void mark_parametric(size_t v) { parametric_[v] = true; }

  // *masked: some iteration's update went through a select (or && / ||) mask.
  bool is_dependent(const CarriedValue& y, bool* masked) {
    const Graph& g = p_.graph;
    if (y.before == kNoNode || y.after.empty()) return false;
    const std::vector<CarriedValue>& carried = carried_;
    for (size_t i = 0; i < y.after.size(); ++i) {
      const NodeId prev = value_before(y, i);
      const std::vector<NodeId> roots = update_roots(g, y.after[i], prev, masked);
      if (roots.empty()) continue;  // unchanged in this iteration
      allowed_.clear();
      forbidden_.clear();
      for (size_t v = 0; v < carried.size(); ++v) {
        const CarriedValue& x = carried[v];
        // y's own value at i is f's root, not something f reads; its previous value is
        // forbidden below.
        if (&x == &y || x.after.size() <= i || x.before == kNoNode) continue;
        auto& set = kinds_[v] == LoopVariableKind::Additive || parametric_[v] ? allowed_ : forbidden_;
        set.insert(x.after[i]);
        set.insert(value_before(x, i));
      }
      forbidden_.insert(prev);
      visited_.clear();
      for (NodeId f : roots)
        if (!reads_only_allowed(f)) return false;
    }
    return true;
  }

 private:
  // Depth-first over f's operands with an explicit stack (bodies can be deep).
  bool reads_only_allowed(NodeId root) {
    const Graph& g = p_.graph;
    std::vector<NodeId> stack{root};
    while (!stack.empty()) {
      const NodeId m = stack.back();
      stack.pop_back();
      if (!visited_.insert(m).second) continue;
      if (++work_ > kWorkLimit) return false;  // give up: classify as plain
      const Node& n = g[m];
      if (n.op == Op::Const) continue;
      if (allowed_.count(m)) continue;
      if (forbidden_.count(m)) return false;
      if (!node_in_loop(p_, m, loop_)) continue;  // C: computed outside the loop
      for (int k = 0; k < n.num_args; ++k) stack.push_back(n.arg(k));
    }
    return true;
  }

  static constexpr size_t kWorkLimit = 4'000'000;
  const Program& p_;
  int loop_;
  const std::vector<CarriedValue>& carried_;
  const std::vector<LoopVariableKind>& kinds_;
  std::vector<bool> parametric_;
  std::unordered_set<NodeId> allowed_, forbidden_, visited_;
  size_t work_ = 0;
};

}  // namespace

std::string_view loop_variable_kind_name(LoopVariableKind k) {
  switch (k) {
    case LoopVariableKind::Constant: return "constant";
    case LoopVariableKind::Additive: return "additive";
    case LoopVariableKind::Dependent: return "dependent";
    case LoopVariableKind::Other: return "other";
  }
  return "?";
}

LoopClassification classify_loop(const Program& program, int loop) {
  const Graph& g = program.graph;
  const LoopInfo& info = program.loops[static_cast<size_t>(loop)];
  LoopClassification result;
  result.variables.assign(info.carried.size(), LoopVariableKind::Other);
  std::vector<CarriedValue> carried(info.carried.size());
  std::vector<bool> usable(info.carried.size());
  for (size_t v = 0; v < info.carried.size(); ++v) {
    usable[v] = filled_values(g, info.carried[v], carried[v]);
    if (!usable[v]) continue;
    if (all_constant(g, carried[v])) result.variables[v] = LoopVariableKind::Constant;
    else if (is_additive(g, carried[v])) result.variables[v] = LoopVariableKind::Additive;
  }
  DependenceChecker checker(program, loop, carried, result.variables);
  // To a fixed point: an unmasked dependent variable may make others dependent.
  for (bool changed = true; changed;) {
    changed = false;
    for (size_t v = 0; v < info.carried.size(); ++v) {
      if (!usable[v] || result.variables[v] != LoopVariableKind::Other) continue;
      bool masked = false;
      if (!checker.is_dependent(carried[v], &masked)) continue;
      result.variables[v] = LoopVariableKind::Dependent;
      if (!masked) checker.mark_parametric(v), changed = true;
    }
  }

  bool any_output = false, all_improving = true;
  for (size_t v = 0; v < info.carried.size(); ++v) {
    if (!info.carried[v].used_after_loop || result.variables[v] == LoopVariableKind::Constant) continue;
    any_output = true;
    all_improving = all_improving && (result.variables[v] == LoopVariableKind::Additive ||
                                      result.variables[v] == LoopVariableKind::Dependent);
  }
  result.loop_class = any_output && all_improving ? LoopClassOverride::Iterative : LoopClassOverride::Plain;
  result.detected = result.loop_class;
  if (info.override_class != LoopClassOverride::Auto) {
    result.overridden = result.loop_class != info.override_class;
    result.loop_class = info.override_class;
  }
  return result;
}

PassOutcome classify_loops(Program& program) {
  size_t iterative = 0, overridden = 0;
  std::vector<int> iterative_loops;
  for (size_t l = 0; l < program.loops.size(); ++l) {
    const LoopClassification c = classify_loop(program, static_cast<int>(l));
    program.loops[l].trace_class = c.loop_class;
    if (c.loop_class == LoopClassOverride::Iterative) {
      ++iterative;
      iterative_loops.push_back(static_cast<int>(l));
    }
    overridden += c.overridden;
  }
  PassOutcome out;
  if (!iterative_loops.empty()) {
    out.removed = filter_trace(program, [&](NodeId id) {
      // Walk the node's loop nest: inside any iterative loop, only its last iteration stays.
      LoopContext c = program.graph[id].loop;
      while (c.loop >= 0 && static_cast<size_t>(c.loop) < program.loops.size()) {
        const LoopInfo& info = program.loops[static_cast<size_t>(c.loop)];
        if (info.trace_class == LoopClassOverride::Iterative && c.iteration != info.iterations - 1) return false;
        c = LoopContext{info.parent, info.parent_iteration};
      }
      return true;
    });
  }
  out.note = std::to_string(program.loops.size()) + " loops: " + std::to_string(iterative) + " iterative, " +
             std::to_string(program.loops.size() - iterative) + " plain (" + std::to_string(overridden) +
             " changed by pragma)";
  return out;
}

}  // namespace st
