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

// build_plan in phases. Each phase reads what the earlier ones decided and fills its own
// tables; run() lists them in order. A phase that finds its invariant broken throws
// std::logic_error naming it: a planner bug, never a property of the program.
class Planner {
 public:
  Planner(const Program& program, bool with_trace)
      : program_(program), g_(program.graph), n_(g_.size()), with_trace_(with_trace) {}

  Plan run() {
    mark_needed();
    place_values();
    collect_users();
    choose_skippable();
    choose_in_place_selects();
    assign_flags();
    choose_fused_pairs();
    find_last_uses();
    choose_fused_selects();
    find_last_uses();
    emit_instructions();
    drop_absorbed();
    link_skip_chains();
    mark_unread_zeros();
    check_no_flag_is_skipped();
    group_plane_writes();
    return std::move(plan_);
  }

 private:
  [[noreturn]] static void broken(const char* phase, NodeId id, const std::string& what) {
    throw std::logic_error(std::string("Executor plan, ") + phase + ": node " + std::to_string(id) + " " + what);
  }

  // Which nodes feed an output or the trace (needed), and which are seen by them (observed).
  // Refuses node ids outside the graph and graphs not in program order.
  void mark_needed() {
    needed_.assign(n_, 0);
    observed_.assign(n_, 0);
    auto check_id = [&](NodeId id, const char* what) {
      if (id >= n_) throw std::invalid_argument(std::string("Executor: ") + what + " names node " +
                                                std::to_string(id) + " outside the graph");
    };
    for (const Output& o : program_.outputs)
      for (NodeId c : o.components) {
        check_id(c, "an output");
        needed_[c] = observed_[c] = 1;
      }
    for (NodeId t : program_.trace) {
      check_id(t, "the trace");
      if (with_trace_) needed_[t] = observed_[t] = 1;
    }
    for (size_t i = n_; i-- > 0;) {
      if (!needed_[i]) continue;
      const Node& nd = g_[static_cast<NodeId>(i)];
      for (int a = 0; a < nd.num_args; ++a) {
        if (nd.arg(a) >= i) throw std::invalid_argument("Executor: node " + std::to_string(i) +
                                                        " uses a later node (graph not in program order)");
        needed_[nd.arg(a)] = 1;
      }
    }
  }

  // Where each needed value lives: scalars (constants, uniforms and ops over them, one
  // ScalarStep each), per-lane inputs, or instruction slots (numbered in program order).
  void place_values() {
    loc_.assign(n_, {});
    instr_of_.assign(n_, kUnused);
    for (NodeId id = 0; id < n_; ++id) {
      if (!needed_[id]) continue;
      const Node& nd = g_[id];
      bool scalar = false;
      ScalarStep step;
      if (nd.op == Op::Const) {
        scalar = true;
        step.kind = ScalarStep::Constant;
        step.value = nd.imm;
      } else if (nd.op == Op::Input) {
        if (nd.imm >= program_.inputs.size()) {  // the interpreter reads such an input as 0
          scalar = true;
          step.kind = ScalarStep::Constant;
        } else if (program_.inputs[nd.imm].kind == InputKind::Uniform) {
          scalar = true;
          step.kind = ScalarStep::Uniform;
          step.value = nd.imm;
          plan_.uniforms_read.push_back(nd.imm);
        } else {
          loc_[id] = {Location::Input, nd.imm};
          plan_.inputs_read.push_back(nd.imm);
          continue;
        }
      } else if (nd.op != Op::Texture && nd.num_args > 0) {
        scalar = true;
        for (int a = 0; a < nd.num_args; ++a) scalar &= loc_[nd.arg(a)].kind == Location::Scalar;
        if (scalar) {
          step.kind = ScalarStep::Compute;
          step.op = nd.op;
          step.type = nd.type;
          step.arg_type = operand_type(g_, nd);
          step.num_args = nd.num_args;
          for (int a = 0; a < nd.num_args; ++a) step.args[a] = loc_[nd.arg(a)].index;
        }
      }
      if (scalar) {
        loc_[id] = {Location::Scalar, static_cast<uint32_t>(plan_.scalar_steps.size())};
        plan_.scalar_steps.push_back(step);
        continue;
      }
      if (!exec::select_kernel(nd.op, nd.type, operand_type(g_, nd)))
        throw std::invalid_argument("Executor: node " + std::to_string(id) + " has op " +
                                    std::string(op_name(nd.op)) + " on " +
                                    std::string(type_name(operand_type(g_, nd))) + ", which has no kernel");
      loc_[id] = {Location::Slot, 0};
      instr_of_[id] = static_cast<int32_t>(instr_nodes_.size());
      instr_nodes_.push_back(id);
    }
    plan_.num_scalars = plan_.scalar_steps.size();
    m_ = instr_nodes_.size();
  }

  // The instruction users of each instruction (scalars have no lane users), in program order.
  void collect_users() {
    user_start_.assign(m_ + 1, 0);
    for (NodeId id : instr_nodes_)
      for (int a = 0; a < g_[id].num_args; ++a)
        if (instr_of_[g_[id].arg(a)] != kUnused) ++user_start_[static_cast<size_t>(instr_of_[g_[id].arg(a)]) + 1];
    for (size_t i = 0; i < m_; ++i) user_start_[i + 1] += user_start_[i];
    users_.assign(user_start_[m_], kNoNode);
    std::vector<uint32_t> fill(user_start_.begin(), user_start_.end() - 1);
    for (NodeId id : instr_nodes_)
      for (int a = 0; a < g_[id].num_args; ++a) {
        const int32_t j = instr_of_[g_[id].arg(a)];
        if (j != kUnused) users_[fill[static_cast<size_t>(j)]++] = id;
      }
  }
  size_t user_count(size_t j) const { return user_start_[j + 1] - user_start_[j]; }

  // Guards usable for skipping: an earlier bool instruction that is computed anyway.
  // A node may be skipped where its guard is false on every lane of a chunk if nothing
  // that still runs can see its value: it is not traced or an output, not a guard, and
  // each user is either skipped with it (its guard implies ours) or masks it out
  // (select(c, x, .) or c && x, with c implying our guard).
  // A node without a usable guard of its own (merges lose theirs) inherits the guard of
  // a skipped user, or the condition of a user that masks it, when the same test passes
  // with it: the break flags of unrolled loops, broken' = broken || (active && cond), read
  // only through active' = active && !broken' and the next iteration's flag, are then
  // skipped with the iterations once a chunk has left the loop.
  // Invariant: a skippable node has a guard, an earlier instruction that is not skippable.
  void choose_skippable() {
    guard_.assign(n_, kNoNode);
    is_guard_.assign(n_, 0);
    skippable_.assign(n_, 0);
    for (NodeId id : instr_nodes_) {
      const NodeId gd = g_[id].guard;
      if (gd == kNoNode || gd >= id || instr_of_[gd] == kUnused || g_[gd].type != Type::Bool) continue;
      guard_[id] = gd;
      is_guard_[gd] = 1;
    }
    // The condition under which `user` reads x, if it masks x: select(c, x, .) or c && x.
    auto mask_of = [&](NodeId user, NodeId x) -> NodeId {
      const Node& un = g_[user];
      if (un.op == Op::Select && un.arg(1) == x && un.arg(2) != x && un.arg(0) != x) return un.arg(0);
      if (un.op == Op::And && un.arg(1) == x && un.arg(0) != x) return un.arg(0);
      if (un.op == Op::And && un.arg(0) == x && un.arg(1) != x) return un.arg(1);
      return kNoNode;
    };
    // Whether x may be skipped where gx is false on every lane: each user is skipped with
    // it (its guard implies gx) or masks it out (a condition implying gx).
    auto skippable_under = [&](size_t j, NodeId gx) {
      const NodeId x = instr_nodes_[j];
      for (uint32_t u = user_start_[j]; u < user_start_[j + 1]; ++u) {
        const NodeId user = users_[u];
        if (skippable_[user] && implies(g_, guard_[user], gx)) continue;
        if (const NodeId c = mask_of(user, x); c != kNoNode && implies(g_, c, gx)) continue;
        return false;
      }
      return true;
    };
    // A guard x may take: an earlier bool instruction (not yet visited, so it stays unskipped).
    auto usable = [&](NodeId gd, NodeId x) {
      return gd != kNoNode && gd < x && instr_of_[gd] != kUnused && g_[gd].type == Type::Bool;
    };
    for (size_t j = m_; j-- > 0;) {
      const NodeId x = instr_nodes_[j];
      if (observed_[x] || is_guard_[x]) continue;
      if (guard_[x] != kNoNode) {
        skippable_[x] = skippable_under(j, guard_[x]);
        continue;
      }
      for (uint32_t u = user_start_[j]; u < user_start_[j + 1] && guard_[x] == kNoNode; ++u) {
        const NodeId user = users_[u];
        // A mask only if it is a guard already: a new one would cost a flag and a fusion.
        const NodeId mask = mask_of(user, x);
        const NodeId candidates[] = {skippable_[user] ? guard_[user] : kNoNode,
                                     mask != kNoNode && is_guard_[mask] ? mask : kNoNode};
        for (const NodeId gd : candidates)
          if (usable(gd, x) && skippable_under(j, gd)) {
            guard_[x] = gd;
            break;
          }
      }
      if (guard_[x] == kNoNode) continue;
      is_guard_[guard_[x]] = 1;
      skippable_[x] = 1;
    }
    for (NodeId id : instr_nodes_)
      if (!skippable_[id]) guard_[id] = kNoNode;  // inferred guards that did not pass
    for (NodeId id : instr_nodes_)
      if (skippable_[id] && (guard_[id] >= id || instr_of_[guard_[id]] == kUnused || skippable_[guard_[id]]))
        broken("skipping", id, "is skippable under a guard that is not an earlier instruction that always runs");
  }

  // In-place selects: x' = select(c, y, x), the carried variables of unrolled loops, with
  // c an always-computed instruction and x an instruction slot. When x dies here (checked
  // once slots are known), x' takes x's slot and the kernel writes only lanes where c
  // holds; and where nothing sees x' early (not observed, not skippable on its own) c
  // gets a flag and a chunk with c false everywhere skips the call: x' already is x.
  void choose_in_place_selects() {
    select_in_place_.assign(n_, 0);
    select_skips_.assign(n_, 0);
    for (NodeId id : instr_nodes_) {
      const Node& nd = g_[id];
      if (nd.op != Op::Select) continue;
      const NodeId c = nd.arg(0), y = nd.arg(1), x = nd.arg(2);
      if (instr_of_[c] == kUnused || instr_of_[x] == kUnused || x == y || x == c || skippable_[c]) continue;
      select_in_place_[id] = 1;
      if (observed_[id] || skippable_[id]) continue;
      select_skips_[id] = 1;
      is_guard_[c] = 1;  // computed in every chunk, never absorbed into a user
    }
  }

  // One flag per guard that skipping consults: does any lane of the chunk hold it?
  void assign_flags() {
    flag_of_.assign(n_, kUnused);
    for (NodeId id : instr_nodes_)
      if (skippable_[id] && flag_of_[guard_[id]] == kUnused) flag_of_[guard_[id]] = static_cast<int32_t>(plan_.num_flags++);
    for (NodeId id : instr_nodes_)
      if (select_skips_[id] && flag_of_[g_[id].arg(0)] == kUnused)
        flag_of_[g_[id].arg(0)] = static_cast<int32_t>(plan_.num_flags++);
  }

  bool f32_op(NodeId id, std::initializer_list<Op> ops) const {
    const Node& nd = g_[id];
    return std::find(ops.begin(), ops.end(), nd.op) != ops.end() && nd.type == Type::F32 &&
           operand_type(g_, nd) == Type::F32;
  }
  bool bool_op(NodeId id, std::initializer_list<Op> ops) const {
    return std::find(ops.begin(), ops.end(), g_[id].op) != ops.end() && g_[id].type == Type::Bool;
  }
  // Integer arithmetic and bit ops (the hashes) whose operands all have the node's type.
  bool int_op(NodeId id) const {
    const Node& nd = g_[id];
    static constexpr Op kOps[] = {Op::Add, Op::Sub, Op::Mul, Op::BitAnd, Op::BitOr, Op::BitXor, Op::Shl, Op::Shr};
    if (std::find(std::begin(kOps), std::end(kOps), nd.op) == std::end(kOps)) return false;
    if (nd.type != Type::I32 && nd.type != Type::U32) return false;
    for (int a = 0; a < nd.num_args; ++a)
      if (g_[nd.arg(a)].type != nd.type) return false;
    return true;
  }
  // Candidates; select_fused_kernel has the final word on each pair.
  bool fusable_second(NodeId id) const {
    return f32_op(id, {Op::Add, Op::Sub, Op::Mul, Op::Min, Op::Max}) || bool_op(id, {Op::And, Op::Or}) || int_op(id);
  }
  bool fusable_first(NodeId id) const {
    return f32_op(id, {Op::Add, Op::Sub, Op::Mul, Op::Min, Op::Max, Op::Abs}) ||
           bool_op(id, {Op::Lt, Op::Le, Op::Gt, Op::Ge, Op::Not, Op::And, Op::Or}) || int_op(id);
  }
  // The operands of `u`'s kernel: P's then U's other one when U absorbs P, else u's own.
  int kernel_args(NodeId u, NodeId (&args)[3]) const {
    const NodeId p = absorbs_[u];
    if (p == kNoNode) {
      for (int a = 0; a < g_[u].num_args; ++a) args[a] = g_[u].arg(a);
      return g_[u].num_args;
    }
    if (select_fused_[u]) {  // select(c, p, x) in x's slot: c, then p's operands
      args[0] = g_[u].arg(0), args[1] = g_[p].arg(0), args[2] = g_[p].arg(1);
      return 3;
    }
    if (squares_[u]) {
      args[0] = g_[p].arg(0), args[1] = g_[p].arg(1);
      return 2;
    }
    const NodeId other = g_[u].arg(g_[u].arg(0) == p ? 1 : 0);
    int k = 0;
    for (int a = 0; a < g_[p].num_args; ++a) args[k++] = g_[p].arg(a);
    args[k++] = other;
    return k;
  }

  // Fused pairs (exec_kernels.h lists them: float arithmetic into float arithmetic,
  // compares and bool ops into And/Or, integer arithmetic and bit ops into the same on one
  // integer type): a P whose only reader is U is computed inside
  // U's kernel (one dispatch and no pass through P's lanes; each op still computes as on
  // its own, so the bits are those of two kernels). P's operands then live until U.
  // Moving P later is safe under skipping: when U runs, P would have run (a skippable
  // P's users run only where P's guard holds on some lane), so P's operands have been
  // computed.
  // A node absorbs at most one producer and is not absorbed itself (3 operands at most).
  void choose_fused_pairs() {
    absorbed_into_.assign(n_, kNoNode);
    absorbs_.assign(n_, kNoNode);
    squares_.assign(n_, 0);  // U = P * P, both operands the absorbed P
    select_fused_.assign(n_, 0);  // set by choose_fused_selects
    for (size_t j = 0; j < m_; ++j) {
      const NodeId u = instr_nodes_[j];
      if (!fusable_second(u)) continue;
      const Node& un = g_[u];
      if (un.op == Op::Mul && un.arg(0) == un.arg(1)) {
        const NodeId p = un.arg(0);
        if (instr_of_[p] == kUnused || !f32_op(p, {Op::Add, Op::Sub, Op::Mul, Op::Min, Op::Max}) || observed_[p] ||
            is_guard_[p] || absorbs_[p] != kNoNode)
          continue;
        if (user_count(static_cast<size_t>(instr_of_[p])) != 2) continue;  // both entries are u's
        const bool scalar[3] = {loc_[g_[p].arg(0)].kind == Location::Scalar, loc_[g_[p].arg(1)].kind == Location::Scalar,
                                false};
        if (!exec::select_fused_square(g_[p].op, scalar)) continue;
        absorbs_[u] = p;
        absorbed_into_[p] = u;
        squares_[u] = 1;
        continue;
      }
      for (int a = 0; a < 2 && absorbs_[u] == kNoNode; ++a) {
        const NodeId p = un.arg(a);
        if (un.arg(1 - a) == p || instr_of_[p] == kUnused || !fusable_first(p) || observed_[p] || is_guard_[p]) continue;
        if (int_op(u) != int_op(p) || (int_op(u) && g_[u].type != g_[p].type)) continue;  // one integer type
        if (user_count(static_cast<size_t>(instr_of_[p])) != 1 || absorbs_[p] != kNoNode) continue;
        absorbs_[u] = p;  // tentatively, for kernel_args
        NodeId args[3];
        const int k = kernel_args(u, args);
        bool scalar[3] = {false, false, false};
        for (int i = 0; i < k; ++i) scalar[i] = loc_[args[i]].kind == Location::Scalar;
        if (!exec::select_fused_kernel(g_[p].op, operand_type(g_, g_[p]), un.op, a == 0, scalar)) {
          absorbs_[u] = kNoNode;
          continue;
        }
        absorbed_into_[p] = u;
      }
    }
    for (NodeId id : instr_nodes_)
      if (const NodeId u = absorbed_into_[id]; u != kNoNode && (absorbs_[u] != id || absorbed_into_[u] != kNoNode))
        broken("fusion", id, "is absorbed into a user that does not absorb it or is absorbed itself");
  }
  // Loop-carried updates x' = select(c, first(a, b), x) with x' in x's slot (x dies at the
  // select, as find_last_uses says) and the select the only reader of first(a, b): the
  // select absorbs it, and its kernel computes and merges in one pass
  // (select_fused_into_kernel). Safe under skipping as fused pairs are: where the select
  // runs, c holds on some lane, so does the guard c implies, and first would have run.
  // A first op that absorbed one of its own producers stays as it is (4 operands).
  void choose_fused_selects() {
    for (size_t j = 0; j < m_; ++j) {
      const NodeId u = instr_nodes_[j];
      const Node& un = g_[u];
      if (!select_in_place_[u] || absorbs_[u] != kNoNode) continue;
      const NodeId p = un.arg(1), x = un.arg(2);
      if (last_use_[static_cast<size_t>(instr_of_[x])] != static_cast<int32_t>(j)) continue;
      if (instr_of_[p] == kUnused || p == un.arg(0) || observed_[p] || is_guard_[p] || absorbs_[p] != kNoNode ||
          absorbed_into_[p] != kNoNode || user_count(static_cast<size_t>(instr_of_[p])) != 1)
        continue;
      const Node& pn = g_[p];
      if (pn.num_args != 2 || operand_type(g_, pn) != pn.type || g_[pn.arg(0)].type != pn.type ||
          g_[pn.arg(1)].type != pn.type)
        continue;
      const bool scalar[3] = {false, loc_[pn.arg(0)].kind == Location::Scalar, loc_[pn.arg(1)].kind == Location::Scalar};
      if (!exec::select_fused_into_kernel(pn.op, pn.type, scalar)) continue;
      absorbs_[u] = p;
      absorbed_into_[p] = u;
      select_fused_[u] = 1;
    }
  }

  NodeId runs_at(NodeId id) const { return absorbed_into_[id] != kNoNode ? absorbed_into_[id] : id; }

  // Liveness: the last instruction reading each value (a fused P's readers read it in U).
  void find_last_uses() {
    last_use_.assign(m_, kUnused);
    for (size_t j = 0; j < m_; ++j)
      for (uint32_t u = user_start_[j]; u < user_start_[j + 1]; ++u)
        last_use_[j] = std::max(last_use_[j], instr_of_[runs_at(users_[u])]);
  }

  uint32_t take_slot() {
    if (!free_slots_.empty()) {
      const uint32_t s = free_slots_.back();
      free_slots_.pop_back();
      return s;
    }
    return static_cast<uint32_t>(plan_.num_slots++);
  }

  // One instruction per node that runs on its own: its kernel, operands and slot (a result
  // takes a free slot; operands give theirs back after their last reader; the result never
  // shares a slot with its own operands, except an in-place select's), and its flags.
  void emit_instructions() {
    plan_.instructions.resize(m_);
    for (size_t j = 0; j < m_; ++j) {
      const NodeId id = instr_nodes_[j];
      const Node& nd = g_[id];
      Instruction& in = plan_.instructions[j];
      in.node = id;
      if (absorbed_into_[id] != kNoNode) {  // runs inside its user: no slot, dropped next
        in.kernel = nullptr;
        continue;
      }
      NodeId args[3];
      const int num_args = kernel_args(id, args);
      const NodeId p = absorbs_[id];
      if (p != kNoNode) {
        bool scalar[3] = {false, false, false};
        for (int i = 0; i < num_args; ++i) scalar[i] = loc_[args[i]].kind == Location::Scalar;
        in.kernel = squares_[id]         ? exec::select_fused_square(g_[p].op, scalar)
                    : select_fused_[id] ? exec::select_fused_into_kernel(g_[p].op, g_[p].type, scalar)
                                        : exec::select_fused_kernel(g_[p].op, operand_type(g_, g_[p]), nd.op,
                                                                    nd.arg(0) == p, scalar);
        in.imm = 0;
      } else {
        in.kernel = exec::select_kernel(nd.op, nd.type, operand_type(g_, nd));
        in.imm = nd.imm;
      }
      in.num_args = static_cast<uint8_t>(num_args);
      auto dies_here = [&](NodeId arg) {
        return instr_of_[arg] != kUnused && last_use_[static_cast<size_t>(instr_of_[arg])] == static_cast<int32_t>(j);
      };
      const bool in_place = select_in_place_[id] && (p == kNoNode || select_fused_[id]) && dies_here(nd.arg(2));
      NodeId reused = kNoNode;  // the operand whose slot the result takes
      if (select_fused_[id] && !in_place) broken("fusion", id, "is a fused select whose 'false' operand lives on");
      if (in_place) {
        reused = nd.arg(2);
        if (!select_fused_[id]) in.kernel = exec::select_into_kernel();
        in.dst = loc_[reused].index;
      } else {
        in.dst = take_slot();
      }
      for (int a = 0; a < num_args; ++a)
        if (loc_[args[a]].kind == Location::Slot && args[a] != reused && loc_[args[a]].index == in.dst)
          broken("slots", id, "writes the slot of one of its own operands");
      loc_[id].index = in.dst;
      for (int a = 0; a < num_args; ++a) {
        const NodeId arg = args[a];
        in.args[a] = loc_[arg];
        bool repeated = false;
        for (int b = 0; b < a; ++b) repeated |= args[b] == arg;
        if (!repeated && arg != reused && dies_here(arg)) free_slots_.push_back(loc_[arg].index);
      }
      if (last_use_[j] == kUnused) free_slots_.push_back(in.dst);
      if (skippable_[id]) {
        in.skip_flag = flag_of_[guard_[id]];
        ++plan_.skippable;
      } else if (in_place && select_skips_[id] && flag_of_[id] == kUnused) {
        // (Not when the select is itself a guard with a flag: skipped, it would leave its
        // flag as the previous chunk had it, while its value here is x's.)
        in.skip_flag = flag_of_[nd.arg(0)];
        guard_[id] = nd.arg(0);  // for the skip chains below: a no-op where c is false
      }
      in.sets_flag = flag_of_[id];
      // Loop masks, active' = active && more: once active is false on every lane of a chunk,
      // so is active', whatever the other operand (absorbed compares included).
      if (nd.op == Op::And && nd.type == Type::Bool)
        for (int a = 0; a < 2 && in.zero_flag < 0; ++a)
          if (nd.arg(a) != p && flag_of_[nd.arg(a)] != kUnused) in.zero_flag = flag_of_[nd.arg(a)];
    }
  }

  // The instructions absorbed into their users leave the list; instr_of follows.
  void drop_absorbed() {
    size_t k = 0;
    for (size_t j = 0; j < m_; ++j) {
      const NodeId id = instr_nodes_[j];
      if (absorbed_into_[id] != kNoNode) {
        instr_of_[id] = kUnused;
        continue;
      }
      plan_.instructions[k] = plan_.instructions[j];
      instr_of_[id] = static_cast<int32_t>(k++);
    }
    plan_.instructions.resize(k);
    m_ = k;
  }

  // When guard G is false on every lane, so is every guard implying G: a skip jumps past
  // the whole stretch of skippable instructions under G or under guards implying it.
  void link_skip_chains() {
    for (size_t j = m_; j-- > 0;) {
      Instruction& in = plan_.instructions[j];
      size_t k = j + 1;
      if (in.skip_flag >= 0) {
        const NodeId gj = guard_[in.node];
        while (k < m_ && plan_.instructions[k].skip_flag >= 0 && implies(g_, guard_[plan_.instructions[k].node], gj))
          k = plan_.instructions[k].skip_to;
      }
      in.skip_to = static_cast<uint32_t>(k);
    }
  }

  // An And whose zero_flag is false is all zero, and then so is its own flag if it has
  // one. Where each instruction reading it is skipped or zeroed when one of those two
  // flags is false, the zeros are never read and need not be stored (the guards and break
  // flags of unrolled loops after the loop ends).
  void mark_unread_zeros() {
    std::vector<uint8_t> gated(m_, 1);
    for (size_t k = 0; k < m_; ++k) {
      const Instruction& reader = plan_.instructions[k];
      NodeId args[3];
      const int num_args = kernel_args(reader.node, args);
      for (int a = 0; a < num_args; ++a) {
        if (instr_of_[args[a]] == kUnused) continue;
        const size_t j = static_cast<size_t>(instr_of_[args[a]]);
        const Instruction& in = plan_.instructions[j];
        auto false_then = [&](int32_t f) { return f >= 0 && (f == in.zero_flag || f == in.sets_flag); };
        if (!false_then(reader.skip_flag) && !false_then(reader.zero_flag)) gated[j] = 0;
      }
    }
    for (size_t j = 0; j < m_; ++j) {
      Instruction& in = plan_.instructions[j];
      in.zero_unread = in.zero_flag >= 0 && !observed_[in.node] && gated[j];
    }
  }

  // A skipped instruction sets no flag, so none that sets one may be skipped (its flag
  // would keep the previous chunk's value).
  void check_no_flag_is_skipped() {
    for (const Instruction& in : plan_.instructions)
      if (in.skip_flag >= 0 && in.sets_flag >= 0) broken("flags", in.node, "is a guard and may be skipped");
    plan_.skips.resize(m_);
    for (size_t j = 0; j < m_; ++j) plan_.skips[j] = {plan_.instructions[j].skip_flag, plan_.instructions[j].skip_to};
  }

  // Planes: grouped per instruction, or written directly from scalars and inputs.
  void group_plane_writes() {
    std::vector<std::vector<PlaneWrite>> per_instr(m_);
    auto add_write = [&](NodeId id, PlaneWrite w) {
      w.type = g_[id].type;
      if (instr_of_[id] != kUnused) per_instr[static_cast<size_t>(instr_of_[id])].push_back(w);
      else plan_.direct_writes.push_back({loc_[id], w});
    };
    for (const Output& o : program_.outputs)
      for (NodeId c : o.components) add_write(c, {static_cast<uint32_t>(plan_.output_planes++), true, Type::F32});
    for (NodeId t : program_.trace) {
      const uint32_t plane = static_cast<uint32_t>(plan_.trace_planes++);
      if (with_trace_) add_write(t, {plane, false, Type::F32});
    }
    for (size_t j = 0; j < m_; ++j) {
      plan_.instructions[j].first_write = static_cast<uint32_t>(plan_.writes.size());
      plan_.instructions[j].num_writes = static_cast<uint32_t>(per_instr[j].size());
      plan_.writes.insert(plan_.writes.end(), per_instr[j].begin(), per_instr[j].end());
    }
  }

  const Program& program_;
  const Graph& g_;
  const size_t n_;
  const bool with_trace_;
  Plan plan_;

  // Per node (n_ entries) unless said otherwise.
  std::vector<uint8_t> needed_, observed_;
  std::vector<Location> loc_;
  std::vector<int32_t> instr_of_;       // the node's instruction index, kUnused for none
  std::vector<NodeId> instr_nodes_;     // per instruction: its node
  size_t m_ = 0;                        // instructions
  std::vector<uint32_t> user_start_;    // per instruction + 1: into users_
  std::vector<NodeId> users_;
  std::vector<NodeId> guard_;           // the guard that skips the node, kNoNode for none
  std::vector<uint8_t> is_guard_, skippable_;
  std::vector<uint8_t> select_in_place_, select_skips_;
  std::vector<int32_t> flag_of_;        // the guard's flag, kUnused for none
  std::vector<NodeId> absorbed_into_, absorbs_;
  std::vector<uint8_t> squares_, select_fused_;
  std::vector<int32_t> last_use_;       // per instruction: the last instruction reading it
  std::vector<uint32_t> free_slots_;
};

}  // namespace

Plan build_plan(const Program& program, bool with_trace) { return Planner(program, with_trace).run(); }

}  // namespace st::exec
