#include "runtime/exec_plan.h"

#include <algorithm>
#include <iterator>
#include <stdexcept>
#include <string>

#include "compiler/scalar_ops.h"

namespace st::exec {
namespace {

constexpr int32_t kUnused = -1;

// Does lane-wise `a` imply `b`? True for b itself and for And chains containing b. Used
// to know that when b is false on every lane, a is too.
bool implies(const Graph& g, NodeId a, NodeId b, int depth = 8) {
  if (a == b) return true;
  if (depth == 0 || a == kNoNode) return false;
  const Node& n = g[a];
  if (n.op != Op::And) return false;
  return implies(g, n.arg(0), b, depth - 1) || implies(g, n.arg(1), b, depth - 1);
}

}  // namespace

Plan build_plan(const Program& program, bool with_trace) {
  const Graph& g = program.graph;
  const size_t n = g.size();
  Plan plan;

  // Which nodes feed an output or the trace.
  std::vector<uint8_t> needed(n, 0), observed(n, 0);
  auto check_id = [&](NodeId id, const char* what) {
    if (id >= n) throw std::invalid_argument(std::string("Executor: ") + what + " names node " +
                                             std::to_string(id) + " outside the graph");
  };
  for (const Output& o : program.outputs)
    for (NodeId c : o.components) {
      check_id(c, "an output");
      needed[c] = observed[c] = 1;
    }
  for (NodeId t : program.trace) {
    check_id(t, "the trace");
    if (with_trace) needed[t] = observed[t] = 1;
  }
  for (size_t i = n; i-- > 0;) {
    if (!needed[i]) continue;
    const Node& nd = g[static_cast<NodeId>(i)];
    for (int a = 0; a < nd.num_args; ++a) {
      if (nd.arg(a) >= i) throw std::invalid_argument("Executor: node " + std::to_string(i) +
                                                      " uses a later node (graph not in program order)");
      needed[nd.arg(a)] = 1;
    }
  }

  // Locations: scalars (constants, uniforms and ops over them), per-lane inputs, slots.
  std::vector<Location> loc(n);
  std::vector<int32_t> instr_of(n, kUnused);
  std::vector<NodeId> instr_nodes;
  for (NodeId id = 0; id < n; ++id) {
    if (!needed[id]) continue;
    const Node& nd = g[id];
    bool scalar = false;
    ScalarStep step;
    if (nd.op == Op::Const) {
      scalar = true;
      step.kind = ScalarStep::Constant;
      step.value = nd.imm;
    } else if (nd.op == Op::Input) {
      if (nd.imm >= program.inputs.size()) {  // the interpreter reads such an input as 0
        scalar = true;
        step.kind = ScalarStep::Constant;
      } else if (program.inputs[nd.imm].kind == InputKind::Uniform) {
        scalar = true;
        step.kind = ScalarStep::Uniform;
        step.value = nd.imm;
        plan.uniforms_read.push_back(nd.imm);
      } else {
        loc[id] = {Location::Input, nd.imm};
        plan.inputs_read.push_back(nd.imm);
        continue;
      }
    } else if (nd.op != Op::Texture && nd.num_args > 0) {
      scalar = true;
      for (int a = 0; a < nd.num_args; ++a) scalar &= loc[nd.arg(a)].kind == Location::Scalar;
      if (scalar) {
        step.kind = ScalarStep::Compute;
        step.op = nd.op;
        step.type = nd.type;
        step.arg_type = operand_type(g, nd);
        step.num_args = nd.num_args;
        for (int a = 0; a < nd.num_args; ++a) step.args[a] = loc[nd.arg(a)].index;
      }
    }
    if (scalar) {
      loc[id] = {Location::Scalar, static_cast<uint32_t>(plan.scalar_steps.size())};
      plan.scalar_steps.push_back(step);
      continue;
    }
    if (!exec::select_kernel(nd.op, nd.type, operand_type(g, nd)))
      throw std::invalid_argument("Executor: node " + std::to_string(id) + " has op " +
                                  std::string(op_name(nd.op)) + " on " +
                                  std::string(type_name(operand_type(g, nd))) + ", which has no kernel");
    loc[id] = {Location::Slot, 0};
    instr_of[id] = static_cast<int32_t>(instr_nodes.size());
    instr_nodes.push_back(id);
  }
  plan.num_scalars = plan.scalar_steps.size();
  size_t m = instr_nodes.size();

  // Users of each instruction (instruction users only; scalars have no lane users).
  std::vector<uint32_t> user_start(m + 1, 0);
  for (NodeId id : instr_nodes)
    for (int a = 0; a < g[id].num_args; ++a)
      if (instr_of[g[id].arg(a)] != kUnused) ++user_start[static_cast<size_t>(instr_of[g[id].arg(a)]) + 1];
  for (size_t i = 0; i < m; ++i) user_start[i + 1] += user_start[i];
  std::vector<NodeId> users(user_start[m]);
  {
    std::vector<uint32_t> fill(user_start.begin(), user_start.end() - 1);
    for (NodeId id : instr_nodes)
      for (int a = 0; a < g[id].num_args; ++a) {
        int32_t j = instr_of[g[id].arg(a)];
        if (j != kUnused) users[fill[static_cast<size_t>(j)]++] = id;
      }
  }

  // Guards usable for skipping: an earlier bool instruction that is computed anyway.
  std::vector<NodeId> guard(n, kNoNode);
  std::vector<uint8_t> is_guard(n, 0);
  for (NodeId id : instr_nodes) {
    NodeId gd = g[id].guard;
    if (gd == kNoNode || gd >= id || instr_of[gd] == kUnused || g[gd].type != Type::Bool) continue;
    guard[id] = gd;
    is_guard[gd] = 1;
  }

  // A node may be skipped where its guard is false on every lane of a chunk if nothing
  // that still runs can see its value: it is not traced or an output, not a guard, and
  // each user is either skipped with it (its guard implies ours) or masks it out
  // (select(c, x, .) or c && x, with c implying our guard).
  // A node without a usable guard of its own (merges lose theirs) inherits the guard of
  // a skipped user when the same test passes with it.
  std::vector<uint8_t> skippable(n, 0);
  for (size_t j = m; j-- > 0;) {
    const NodeId x = instr_nodes[j];
    if (observed[x] || is_guard[x]) continue;
    if (guard[x] == kNoNode) {
      for (uint32_t u = user_start[j]; u < user_start[j + 1]; ++u)
        if (skippable[users[u]] && guard[users[u]] < x) {
          guard[x] = guard[users[u]];
          break;
        }
      if (guard[x] == kNoNode) continue;
      is_guard[guard[x]] = 1;  // an earlier node: not yet visited, so it stays unskipped
    }
    const NodeId gx = guard[x];
    bool ok = true;
    for (uint32_t u = user_start[j]; u < user_start[j + 1] && ok; ++u) {
      const NodeId user = users[u];
      const Node& un = g[user];
      if (skippable[user] && implies(g, guard[user], gx)) continue;
      // Masked: x is read only where a condition implying our guard holds.
      if (un.op == Op::Select && un.arg(1) == x && un.arg(2) != x && un.arg(0) != x && implies(g, un.arg(0), gx))
        continue;
      if (un.op == Op::And && ((un.arg(1) == x && un.arg(0) != x && implies(g, un.arg(0), gx)) ||
                               (un.arg(0) == x && un.arg(1) != x && implies(g, un.arg(1), gx))))
        continue;
      ok = false;
    }
    skippable[x] = ok;
  }
  for (NodeId id : instr_nodes)
    if (!skippable[id]) guard[id] = kNoNode;  // inferred guards that did not pass

  // In-place selects: x' = select(c, y, x), the carried variables of unrolled loops, with
  // c an always-computed instruction and x an instruction slot. When x dies here (checked
  // once slots are known), x' takes x's slot and the kernel writes only lanes where c
  // holds; and where nothing sees x' early (not observed, not skippable on its own) c
  // gets a flag and a chunk with c false everywhere skips the call: x' already is x.
  std::vector<uint8_t> select_in_place(n, 0), select_skips(n, 0);
  for (NodeId id : instr_nodes) {
    const Node& nd = g[id];
    if (nd.op != Op::Select) continue;
    const NodeId c = nd.arg(0), y = nd.arg(1), x = nd.arg(2);
    if (instr_of[c] == kUnused || instr_of[x] == kUnused || x == y || x == c || skippable[c]) continue;
    select_in_place[id] = 1;
    if (observed[id] || skippable[id]) continue;
    select_skips[id] = 1;
    is_guard[c] = 1;  // computed in every chunk, never absorbed into a user
  }

  // Flags for the guards that skipping consults.
  std::vector<int32_t> flag_of(n, kUnused);
  for (NodeId id : instr_nodes)
    if (skippable[id] && flag_of[guard[id]] == kUnused) flag_of[guard[id]] = static_cast<int32_t>(plan.num_flags++);
  for (NodeId id : instr_nodes)
    if (select_skips[id] && flag_of[g[id].arg(0)] == kUnused)
      flag_of[g[id].arg(0)] = static_cast<int32_t>(plan.num_flags++);

  // Fused pairs (exec_kernels.h lists them: float arithmetic into float arithmetic,
  // compares and bool ops into And/Or, integer arithmetic and bit ops into the same on one
  // integer type): a P whose only reader is U is computed inside
  // U's kernel (one dispatch and no pass through P's lanes; each op still computes as on
  // its own, so the bits are those of two kernels). P's operands then live until U.
  // Moving P later is safe under skipping: when U runs, P would have run (a skippable
  // P's users run only where P's guard holds on some lane), so P's operands have been
  // computed.
  // A node absorbs at most one producer and is not absorbed itself (3 operands at most).
  std::vector<NodeId> absorbed_into(n, kNoNode), absorbs(n, kNoNode);
  auto f32_op = [&](NodeId id, std::initializer_list<Op> ops) {
    const Node& nd = g[id];
    return std::find(ops.begin(), ops.end(), nd.op) != ops.end() && nd.type == Type::F32 &&
           operand_type(g, nd) == Type::F32;
  };
  auto bool_op = [&](NodeId id, std::initializer_list<Op> ops) {
    return std::find(ops.begin(), ops.end(), g[id].op) != ops.end() && g[id].type == Type::Bool;
  };
  // Integer arithmetic and bit ops (the hashes) whose operands all have the node's type.
  auto int_op = [&](NodeId id) {
    const Node& nd = g[id];
    static constexpr Op kOps[] = {Op::Add, Op::Sub, Op::Mul, Op::BitAnd, Op::BitOr, Op::BitXor, Op::Shl, Op::Shr};
    if (std::find(std::begin(kOps), std::end(kOps), nd.op) == std::end(kOps)) return false;
    if (nd.type != Type::I32 && nd.type != Type::U32) return false;
    for (int a = 0; a < nd.num_args; ++a)
      if (g[nd.arg(a)].type != nd.type) return false;
    return true;
  };
  // Candidates; select_fused_kernel has the final word on each pair.
  auto fusable_second = [&](NodeId id) {
    return f32_op(id, {Op::Add, Op::Sub, Op::Mul, Op::Min, Op::Max}) || bool_op(id, {Op::And, Op::Or}) || int_op(id);
  };
  auto fusable_first = [&](NodeId id) {
    return f32_op(id, {Op::Add, Op::Sub, Op::Mul, Op::Min, Op::Max, Op::Abs}) ||
           bool_op(id, {Op::Lt, Op::Le, Op::Gt, Op::Ge, Op::Not, Op::And, Op::Or}) || int_op(id);
  };
  // Operands of the fused kernel for U absorbing P.
  std::vector<uint8_t> squares(n, 0);  // U = P * P, both operands the absorbed P
  auto fused_args = [&](NodeId u, NodeId p, NodeId (&args)[3]) {
    const Node& un = g[u];
    if (squares[u]) {
      args[0] = g[p].arg(0), args[1] = g[p].arg(1);
      return 2;
    }
    const NodeId other = un.arg(un.arg(0) == p ? 1 : 0);
    int k = 0;
    for (int a = 0; a < g[p].num_args; ++a) args[k++] = g[p].arg(a);
    args[k++] = other;
    return k;
  };
  for (size_t j = 0; j < m; ++j) {
    const NodeId u = instr_nodes[j];
    if (!fusable_second(u)) continue;
    const Node& un = g[u];
    if (un.op == Op::Mul && un.arg(0) == un.arg(1)) {
      const NodeId p = un.arg(0);
      if (instr_of[p] == kUnused || !f32_op(p, {Op::Add, Op::Sub, Op::Mul, Op::Min, Op::Max}) || observed[p] ||
          is_guard[p] || absorbs[p] != kNoNode)
        continue;
      const size_t jp = static_cast<size_t>(instr_of[p]);
      if (user_start[jp + 1] - user_start[jp] != 2) continue;  // both entries are u's
      const bool scalar[3] = {loc[g[p].arg(0)].kind == Location::Scalar, loc[g[p].arg(1)].kind == Location::Scalar,
                              false};
      if (!exec::select_fused_square(g[p].op, scalar)) continue;
      absorbs[u] = p;
      absorbed_into[p] = u;
      squares[u] = 1;
      continue;
    }
    for (int a = 0; a < 2 && absorbs[u] == kNoNode; ++a) {
      const NodeId p = un.arg(a);
      if (un.arg(1 - a) == p || instr_of[p] == kUnused || !fusable_first(p) || observed[p] || is_guard[p]) continue;
      if (int_op(u) != int_op(p) || (int_op(u) && g[u].type != g[p].type)) continue;  // one integer type
      const size_t jp = static_cast<size_t>(instr_of[p]);
      if (user_start[jp + 1] - user_start[jp] != 1 || absorbs[p] != kNoNode) continue;
      NodeId args[3];
      const int k = fused_args(u, p, args);
      bool scalar[3] = {false, false, false};
      for (int i = 0; i < k; ++i) scalar[i] = loc[args[i]].kind == Location::Scalar;
      if (!exec::select_fused_kernel(g[p].op, operand_type(g, g[p]), un.op, a == 0, scalar)) continue;
      absorbs[u] = p;
      absorbed_into[p] = u;
    }
  }
  auto runs_at = [&](NodeId id) { return absorbed_into[id] != kNoNode ? absorbed_into[id] : id; };

  // Liveness: the last instruction reading each value.
  std::vector<int32_t> last_use(m, kUnused);
  for (size_t j = 0; j < m; ++j)
    for (uint32_t u = user_start[j]; u < user_start[j + 1]; ++u)
      last_use[j] = std::max(last_use[j], instr_of[runs_at(users[u])]);

  // Instructions with slots: a result takes a free slot; operands give theirs back after
  // their last reader (the result never shares a slot with its own operands).
  plan.instructions.resize(m);
  std::vector<uint32_t> free_slots;
  auto take = [&]() -> uint32_t {
    if (!free_slots.empty()) {
      uint32_t s = free_slots.back();
      free_slots.pop_back();
      return s;
    }
    return static_cast<uint32_t>(plan.num_slots++);
  };
  for (size_t j = 0; j < m; ++j) {
    const NodeId id = instr_nodes[j];
    const Node& nd = g[id];
    Instruction& in = plan.instructions[j];
    in.node = id;
    if (absorbed_into[id] != kNoNode) {  // runs inside its user: no slot, removed below
      in.kernel = nullptr;
      continue;
    }
    // Operands: P's two then U's other one when U absorbs P, else the node's own.
    NodeId args[3];
    int num_args = 0;
    const NodeId p = absorbs[id];
    if (p != kNoNode) {
      num_args = fused_args(id, p, args);
      bool scalar[3] = {false, false, false};
      for (int i = 0; i < num_args; ++i) scalar[i] = loc[args[i]].kind == Location::Scalar;
      in.kernel = squares[id] ? exec::select_fused_square(g[p].op, scalar)
                              : exec::select_fused_kernel(g[p].op, operand_type(g, g[p]), nd.op, nd.arg(0) == p, scalar);
      in.imm = 0;
    } else {
      for (int a = 0; a < nd.num_args; ++a) args[num_args++] = nd.arg(a);
      in.kernel = exec::select_kernel(nd.op, nd.type, operand_type(g, nd));
      in.imm = nd.imm;
    }
    in.num_args = static_cast<uint8_t>(num_args);
    auto dies_here = [&](NodeId arg) {
      return instr_of[arg] != kUnused && last_use[static_cast<size_t>(instr_of[arg])] == static_cast<int32_t>(j);
    };
    const bool in_place = select_in_place[id] && p == kNoNode && dies_here(nd.arg(2));
    NodeId reused = kNoNode;  // the operand whose slot the result takes
    if (in_place) {
      reused = nd.arg(2);
      in.kernel = exec::select_into_kernel();
      in.dst = loc[reused].index;
    } else {
      in.dst = take();
    }
    loc[id].index = in.dst;
    for (int a = 0; a < num_args; ++a) {
      const NodeId arg = args[a];
      in.args[a] = loc[arg];
      bool repeated = false;
      for (int b = 0; b < a; ++b) repeated |= args[b] == arg;
      if (!repeated && arg != reused && dies_here(arg)) free_slots.push_back(loc[arg].index);
    }
    if (last_use[j] == kUnused) free_slots.push_back(in.dst);
    if (skippable[id]) {
      in.skip_flag = flag_of[guard[id]];
      ++plan.skippable;
    } else if (in_place && select_skips[id] && flag_of[id] == kUnused) {
      // (Not when the select is itself a guard with a flag: skipped, it would leave its
      // flag as the previous chunk had it, while its value here is x's.)
      in.skip_flag = flag_of[nd.arg(0)];
      guard[id] = nd.arg(0);  // for the skip chains below: a no-op where c is false
    }
    in.sets_flag = flag_of[id];
    // Loop masks, active' = active && more: once active is false on every lane of a chunk,
    // so is active', whatever the other operand (absorbed compares included).
    if (nd.op == Op::And && nd.type == Type::Bool)
      for (int a = 0; a < 2 && in.zero_flag < 0; ++a)
        if (nd.arg(a) != p && flag_of[nd.arg(a)] != kUnused) in.zero_flag = flag_of[nd.arg(a)];
  }
  {  // drop the absorbed instructions
    size_t k = 0;
    for (size_t j = 0; j < m; ++j) {
      const NodeId id = instr_nodes[j];
      if (absorbed_into[id] != kNoNode) {
        instr_of[id] = kUnused;
        continue;
      }
      plan.instructions[k] = plan.instructions[j];
      instr_of[id] = static_cast<int32_t>(k++);
    }
    plan.instructions.resize(k);
    m = k;
  }
  // When guard G is false on every lane, so is every guard implying G: a skip jumps past
  // the whole stretch of skippable instructions under G or under guards implying it.
  for (size_t j = m; j-- > 0;) {
    Instruction& in = plan.instructions[j];
    size_t k = j + 1;
    if (in.skip_flag >= 0) {
      const NodeId gj = guard[in.node];
      while (k < m && plan.instructions[k].skip_flag >= 0 && implies(g, guard[plan.instructions[k].node], gj))
        k = plan.instructions[k].skip_to;
    }
    in.skip_to = static_cast<uint32_t>(k);
  }
  // An And whose zero_flag is false is all zero; where each instruction reading it is
  // skipped or zeroed when the And's own flag is false (which it then is), the zeros are
  // never read, and need not be stored (the guards of unrolled loops after the loop ends:
  // sdf_raymarch has some 500 per chunk).
  {
    std::vector<uint8_t> gated(m, 1);
    for (size_t k = 0; k < m; ++k) {
      const Instruction& reader = plan.instructions[k];
      const NodeId u = reader.node;
      NodeId args[3];
      int num_args = 0;
      if (absorbs[u] != kNoNode) num_args = fused_args(u, absorbs[u], args);
      else
        for (int a = 0; a < g[u].num_args; ++a) args[num_args++] = g[u].arg(a);
      for (int a = 0; a < num_args; ++a) {
        if (instr_of[args[a]] == kUnused) continue;
        const size_t j = static_cast<size_t>(instr_of[args[a]]);
        const int32_t f = plan.instructions[j].sets_flag;
        if (f < 0 || (reader.skip_flag != f && reader.zero_flag != f)) gated[j] = 0;
      }
    }
    for (size_t j = 0; j < m; ++j) {
      Instruction& in = plan.instructions[j];
      in.zero_unread = in.zero_flag >= 0 && in.sets_flag >= 0 && !observed[in.node] && gated[j];
    }
  }
  // A skipped instruction sets no flag, so none that sets one may be skipped (its flag
  // would keep the previous chunk's value).
  for (const Instruction& in : plan.instructions)
    if (in.skip_flag >= 0 && in.sets_flag >= 0)
      throw std::logic_error("Executor: node " + std::to_string(in.node) + " is a guard and may be skipped");
  plan.skips.resize(m);
  for (size_t j = 0; j < m; ++j) plan.skips[j] = {plan.instructions[j].skip_flag, plan.instructions[j].skip_to};

  // Planes: grouped per instruction, or written directly from scalars and inputs.
  std::vector<std::vector<PlaneWrite>> per_instr(m);
  auto add_write = [&](NodeId id, PlaneWrite w) {
    w.type = g[id].type;
    if (instr_of[id] != kUnused) per_instr[static_cast<size_t>(instr_of[id])].push_back(w);
    else plan.direct_writes.push_back({loc[id], w});
  };
  for (const Output& o : program.outputs)
    for (NodeId c : o.components) add_write(c, {static_cast<uint32_t>(plan.output_planes++), true, Type::F32});
  for (NodeId t : program.trace) {
    const uint32_t plane = static_cast<uint32_t>(plan.trace_planes++);
    if (with_trace) add_write(t, {plane, false, Type::F32});
  }
  for (size_t j = 0; j < m; ++j) {
    plan.instructions[j].first_write = static_cast<uint32_t>(plan.writes.size());
    plan.instructions[j].num_writes = static_cast<uint32_t>(per_instr[j].size());
    plan.writes.insert(plan.writes.end(), per_instr[j].begin(), per_instr[j].end());
  }

  return plan;
}

}  // namespace st::exec
