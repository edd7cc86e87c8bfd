#include "compiler/fp_mesa.h"

#include <algorithm>
#include <bit>
#include <deque>
#include <unordered_map>
#include <utility>

#include "compiler/scalar_ops.h"

namespace st {
namespace {

bool is_comparison(Op op) {
  return op == Op::Lt || op == Op::Le || op == Op::Gt || op == Op::Ge || op == Op::Eq || op == Op::Ne;
}
bool is_commutative(Op op) {
  return op == Op::Add || op == Op::Mul || op == Op::Min || op == Op::Max || op == Op::Eq || op == Op::Ne ||
         op == Op::And || op == Op::Or || op == Op::Xor || op == Op::BitAnd || op == Op::BitOr || op == Op::BitXor;
}

// A float sum seen as NIR sees it: a + b, with a subtraction a - b being a + (-b).
struct Sum {
  uint32_t a = 0, b = 0;
  bool negate_b = false;
};

// The graph as NIR's algebraic pass sees it while it works: nodes that can be replaced (a
// replaced node forwards to its replacement), use counts, and common subexpressions merged
// with commutative operands in either order (nir_opt_cse), which is what the rules'
// "used once" conditions count. Ids below the old graph's size are its nodes.
class Pool {
 public:
  struct PNode {
    Op op = Op::Const;
    Type type = Type::F32;
    uint8_t num_args = 0;
    uint32_t args[3] = {0, 0, 0};
    uint32_t imm = 0;
    uint32_t origin = 0;  // the old node whose source attributes it takes
  };

  explicit Pool(const Program& p) : program_(p) {
    const Graph& g = p.graph;
    for (NodeId id = 0; id < g.size(); ++id) {
      const Node& n = g[id];
      PNode pn{n.op, n.type, n.num_args, {n.args[0], n.args[1], n.args[2]}, n.imm, id};
      nodes_.push_back(pn);
      forward_.push_back(kNoNode);
      exact_.push_back(0);
      const uint32_t same = find_or_insert(id);
      if (same != id) forward_[id] = same;
    }
    std::vector<uint32_t> stack(p.precise_values.begin(), p.precise_values.end());
    while (!stack.empty()) {
      const uint32_t id = resolve(stack.back());
      stack.pop_back();
      if (exact_[id]) continue;
      exact_[id] = 1;
      for (int i = 0; i < nodes_[id].num_args; ++i) stack.push_back(nodes_[id].args[i]);
    }
    count_uses();
  }

  uint32_t size() const { return uint32_t(nodes_.size()); }
  uint32_t resolve(uint32_t id) const {
    while (forward_[id] != kNoNode) id = forward_[id];
    return id;
  }
  const PNode& node(uint32_t id) const { return nodes_[id]; }
  uint32_t arg(uint32_t id, int i) const { return resolve(nodes_[id].args[i]); }
  bool exact(uint32_t id) const { return exact_[id] != 0; }
  uint32_t uses(uint32_t id) const { return uses_[id]; }
  bool is_const(uint32_t id) const { return nodes_[id].op == Op::Const; }
  bool is_f32(uint32_t id) const { return nodes_[id].type == Type::F32; }
  float value(uint32_t id) const { return std::bit_cast<float>(nodes_[id].imm); }

  // A node (found if it exists, folded if its operands are constants), used by one more node.
  uint32_t make(Op op, Type type, std::initializer_list<uint32_t> args, uint32_t origin, uint32_t imm = 0) {
    PNode pn;
    pn.op = op;
    pn.type = type;
    pn.imm = imm;
    pn.origin = origin;
    bool all_const = args.size() > 0;
    for (uint32_t a : args) {
      pn.args[pn.num_args++] = resolve(a);
      all_const = all_const && is_const(resolve(a));
    }
    if (all_const) {
      Value v[3];
      for (int i = 0; i < pn.num_args; ++i) v[i] = Value{nodes_[pn.args[i]].imm};
      const Type arg_type = op == Op::Select ? nodes_[pn.args[1]].type : nodes_[pn.args[0]].type;
      return make(Op::Const, type, {}, origin, eval_op(op, type, arg_type, v[0], v[1], v[2]).bits);
    }
    nodes_.push_back(pn);
    forward_.push_back(kNoNode);
    exact_.push_back(0);
    uses_.push_back(0);
    const uint32_t id = size() - 1;
    const uint32_t same = find_or_insert(id);
    if (same != id) {
      nodes_.pop_back();
      forward_.pop_back();
      exact_.pop_back();
      uses_.pop_back();
      return same;
    }
    for (int i = 0; i < pn.num_args; ++i) ++uses_[pn.args[i]];
    return id;
  }

  // Every reader of `id` reads `by` from now on; `id` is gone, and so are its reads.
  void replace(uint32_t id, uint32_t by) {
    forward_[id] = by;
    uses_[by] += uses_[id];
    uses_[id] = 0;
    for (int i = 0; i < nodes_[id].num_args; ++i) {
      uint32_t& u = uses_[resolve(nodes_[id].args[i])];
      if (u > 0) --u;
    }
  }

  // Use counts of the live graph (NIR's dead-code pass between rounds) as NIR counts them in
  // a loop body, where Mesa's rules first run, before it unrolls the loop: the readers in the
  // value's own iteration, nothing for the copies of a nested loop's body past its first
  // iteration, and one in all for a value read beyond its iteration (below).
  void count_uses() {
    uses_.assign(nodes_.size(), 0);
    std::vector<char> live(nodes_.size(), 0), beyond(nodes_.size(), 0);
    std::vector<uint32_t> stack;
    for (const Output& o : program_.outputs)
      for (NodeId c : o.components) {
        const uint32_t id = resolve(c);
        ++uses_[id];
        stack.push_back(id);
      }
    while (!stack.empty()) {
      const uint32_t id = stack.back();
      stack.pop_back();
      if (live[id]) continue;
      live[id] = 1;
      const LoopContext& user = program_.graph[nodes_[id].origin].loop;
      for (int i = 0; i < nodes_[id].num_args; ++i) {
        const uint32_t a = arg(id, i);
        stack.push_back(a);
        switch (relation(program_.graph[nodes_[a].origin].loop, user)) {
          case Relation::Body: ++uses_[a]; break;
          case Relation::Copy: break;
          case Relation::Beyond: beyond[a] = 1; break;
        }
      }
    }
    // A value carried out of its iteration counts as used once, whatever else reads it in
    // its own: so Mesa treats the new z of a Julia loop that also tests dot(z, z) for its
    // escape (the final NIR of shaders/conformance/julia_mat2.glsl, docs/MESA_FP.md §3).
    for (size_t id = 0; id < nodes_.size(); ++id)
      if (beyond[id]) uses_[id] = 1;
  }

 private:
  struct Key {
    Op op;
    Type type;
    uint32_t imm;
    uint32_t args[3];
    bool operator==(const Key& k) const {
      return op == k.op && type == k.type && imm == k.imm && std::equal(args, args + 3, k.args);
    }
  };
  struct KeyHash {
    size_t operator()(const Key& k) const {
      uint64_t h = 1469598103934665603ull;
      for (uint64_t v : {uint64_t(k.op) | uint64_t(k.type) << 8, uint64_t(k.imm), uint64_t(k.args[0]),
                         uint64_t(k.args[1]), uint64_t(k.args[2])})
        h = (h ^ v) * 1099511628211ull;
      return size_t(h);
    }
  };
  uint32_t find_or_insert(uint32_t id) {
    const PNode& n = nodes_[id];
    Key k{n.op, n.type, n.imm, {kNoNode, kNoNode, kNoNode}};
    for (int i = 0; i < n.num_args; ++i) k.args[i] = resolve(n.args[i]);
    if (n.num_args == 2 && is_commutative(n.op) && k.args[1] < k.args[0]) std::swap(k.args[0], k.args[1]);
    return table_.emplace(k, id).first->second;
  }

  // Where a reader stands seen from a value's loop body: in it (or in the first iteration of
  // a loop nested in it), in a later copy of a nested loop's body, or beyond the body.
  enum class Relation { Body, Copy, Beyond };
  Relation relation(const LoopContext& value, const LoopContext& reader) const {
    bool copy = false;
    for (int l = reader.loop, it = reader.iteration; l != -1;) {
      if (l == value.loop) return it != value.iteration ? Relation::Beyond : copy ? Relation::Copy : Relation::Body;
      copy = copy || it > 0;
      const LoopInfo& info = program_.loops[size_t(l)];
      l = info.parent;
      it = info.parent_iteration;
    }
    if (value.loop != -1) return Relation::Beyond;
    return copy ? Relation::Copy : Relation::Body;
  }

  const Program& program_;
  std::vector<PNode> nodes_;
  std::vector<uint32_t> forward_;
  std::vector<char> exact_;
  std::vector<uint32_t> uses_;
  std::unordered_map<Key, uint32_t, KeyHash> table_;
};

// The rules, each tried on one node; a rule returns the node's replacement or kNoNode.
class Rules {
 public:
  explicit Rules(Pool& pool) : p_(pool) {}

  uint32_t apply(uint32_t id) {
    const Pool::PNode& n = p_.node(id);
    if (n.num_args != 2 || p_.exact(id)) return kNoNode;
    origin_ = n.origin;
    const uint32_t x = p_.arg(id, 0), y = p_.arg(id, 1);
    if (!p_.is_f32(x) || !p_.is_f32(y)) return kNoNode;
    const bool once = p_.uses(id) <= 1;
    if (n.type == Type::F32 && (n.op == Op::Add || n.op == Op::Sub)) {
      uint32_t r = cancel(x, y, n.op == Op::Sub);
      if (r == kNoNode && n.op == Op::Add) r = distribute(x, y);
      if (r == kNoNode) r = reassociate_sum_constants(x, y, n.op == Op::Sub);
      if (r == kNoNode && once) r = sum_constant_upwards(x, y, n.op == Op::Sub);
      if (r == kNoNode && once && n.op == Op::Add) r = sum_constant_upwards(y, x, false);
      return r;
    }
    if (n.type == Type::F32 && n.op == Op::Mul) return reassociate_product_constants(x, y, once);
    if (n.type == Type::F32 && n.op == Op::Pow) return power(x, y);
    if (n.type == Type::Bool && is_comparison(n.op)) return compare(n.op, x, y);
    return kNoNode;
  }

 private:
  uint32_t make(Op op, uint32_t x, uint32_t y) { return p_.make(op, Type::F32, {x, y}, origin_); }
  uint32_t constant(float v) { return p_.make(Op::Const, Type::F32, {}, origin_, std::bit_cast<uint32_t>(v)); }
  uint32_t negate(uint32_t x) {
    if (p_.node(x).op == Op::Neg) return p_.arg(x, 0);
    return p_.make(Op::Neg, Type::F32, {x}, origin_);
  }
  uint32_t add(uint32_t x, uint32_t y, bool subtract) { return make(subtract ? Op::Sub : Op::Add, x, y); }
  // The constant s1*c1 + s2*c2, folded as NIR folds the sum of two (possibly negated) constants.
  uint32_t fold_sum(uint32_t c1, bool neg1, uint32_t c2, bool neg2) {
    return make(Op::Add, constant(neg1 ? -p_.value(c1) : p_.value(c1)), constant(neg2 ? -p_.value(c2) : p_.value(c2)));
  }
  bool sum_of(uint32_t id, Sum& s) const {
    const Pool::PNode& n = p_.node(id);
    if (n.type != Type::F32 || (n.op != Op::Add && n.op != Op::Sub)) return false;
    s = {p_.arg(id, 0), p_.arg(id, 1), n.op == Op::Sub};
    return true;
  }
  bool is_mul(uint32_t id) const { return p_.node(id).op == Op::Mul && p_.is_f32(id); }

  // ~fadd(fneg(a), fadd(a, b)) -> b and ~fadd(a, fadd(fneg(a), b)) -> b: for r = x (+|-) y,
  // one side the negation of a term of the other side's sum.
  uint32_t cancel(uint32_t x, uint32_t y, bool subtract) {
    for (int side = 0; side < 2; ++side) {
      // t: the lone term with its sign; u: the sum.
      uint32_t t = side == 0 ? y : x, u = side == 0 ? x : y;
      bool t_neg = side == 0 && subtract;
      if (side == 1 && subtract) continue;  // t - (sum): fneg of a sum, which the rules leave
      if (p_.node(t).op == Op::Neg && p_.is_f32(t)) {
        t = p_.arg(t, 0);
        t_neg = !t_neg;
      }
      Sum s;
      if (!sum_of(u, s)) continue;
      // sum = a + b or a - b; the lone term cancels a when it is -a, b when it is -b (a - b: +b).
      if (t == s.a && t_neg) return s.negate_b ? negate(s.b) : s.b;
      if (t == s.b && t_neg != s.negate_b) return s.a;
    }
    return kNoNode;
  }

  // ~fadd(fmul(a, b), fmul(a, c)) -> fmul(a, fadd(b, c)).
  uint32_t distribute(uint32_t x, uint32_t y) {
    if (!is_mul(x) || !is_mul(y)) return kNoNode;
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j)
        if (p_.arg(x, i) == p_.arg(y, j)) return make(Op::Mul, p_.arg(x, i), add(p_.arg(x, 1 - i), p_.arg(y, 1 - j), false));
    return kNoNode;
  }

  // ~fadd(#a, fadd(b, #c)) -> fadd(fadd(a, c), b), and its form with fneg(fadd(b, #c)).
  uint32_t reassociate_sum_constants(uint32_t x, uint32_t y, bool subtract) {
    for (int side = 0; side < 2; ++side) {
      const uint32_t k = side == 0 ? x : y;
      uint32_t other = side == 0 ? y : x;
      const bool k_neg = side == 1 && subtract;
      bool s_neg = side == 0 && subtract;
      if (!p_.is_const(k)) continue;
      if (p_.node(other).op == Op::Neg && p_.is_f32(other)) {
        other = p_.arg(other, 0);
        s_neg = !s_neg;
      }
      Sum s;
      if (!sum_of(other, s) || p_.is_const(s.a) == p_.is_const(s.b)) continue;
      const bool const_second = p_.is_const(s.b);
      const uint32_t c = const_second ? s.b : s.a, w = const_second ? s.a : s.b;
      const bool c_neg = const_second && s.negate_b, w_neg = !const_second && s.negate_b;
      return add(fold_sum(k, k_neg, c, c_neg != s_neg), w, w_neg != s_neg);
    }
    return kNoNode;
  }

  // ~fadd(is_used_once)(fadd(is_used_once)(a, b), #c) -> fadd(fadd(a, c), b), a and b not
  // constant: r = S + #c or S - #c.
  uint32_t sum_constant_upwards(uint32_t x, uint32_t y, bool subtract) {
    Sum s;
    if (!p_.is_const(y) || !sum_of(x, s) || p_.uses(x) > 1 || p_.is_const(s.a) || p_.is_const(s.b)) return kNoNode;
    return add(add(s.a, y, subtract), s.b, s.negate_b);
  }

  // ~fmul(#a, fmul(b, #c)) -> fmul(fmul(a, c), b), and
  // ~fmul(is_used_once)(fmul(is_used_once)(a, b), #c) -> fmul(fmul(a, c), b).
  uint32_t reassociate_product_constants(uint32_t x, uint32_t y, bool once) {
    for (int side = 0; side < 2; ++side) {
      const uint32_t k = side == 0 ? x : y, m = side == 0 ? y : x;
      if (!p_.is_const(k) || !is_mul(m)) continue;
      const uint32_t m0 = p_.arg(m, 0), m1 = p_.arg(m, 1);
      if (p_.is_const(m0) != p_.is_const(m1))
        return make(Op::Mul, make(Op::Mul, k, p_.is_const(m1) ? m1 : m0), p_.is_const(m1) ? m0 : m1);
      if (once && p_.uses(m) <= 1 && !p_.is_const(m0)) return make(Op::Mul, make(Op::Mul, m0, k), m1);
    }
    return kNoNode;
  }

  // ~flt(fadd(is_used_once)(a, #b), #c) -> flt(a, fadd(c, fneg(b))) and
  // ~flt(fadd(is_used_once)(a, b), 0.0) -> flt(a, fneg(b)), either way round; likewise for
  // every comparison.
  uint32_t compare(Op op, uint32_t x, uint32_t y) {
    for (int side = 0; side < 2; ++side) {
      const uint32_t k = side == 0 ? y : x, u = side == 0 ? x : y;
      Sum s;
      if (!p_.is_const(k) || !sum_of(u, s) || p_.uses(u) > 1) continue;
      uint32_t lhs, rhs;  // u cmp k becomes lhs cmp rhs
      if (p_.is_const(s.a) != p_.is_const(s.b)) {
        const bool const_second = p_.is_const(s.b);
        const uint32_t c = const_second ? s.b : s.a, w = const_second ? s.a : s.b;
        const bool c_neg = const_second && s.negate_b, w_neg = !const_second && s.negate_b;
        lhs = w_neg ? negate(w) : w;
        rhs = fold_sum(k, false, c, !c_neg);
      } else if (!p_.is_const(s.a) && p_.node(k).imm == 0) {
        lhs = s.a;
        rhs = s.negate_b ? s.b : negate(s.b);
      } else {
        continue;
      }
      return side == 0 ? p_.make(op, Type::Bool, {lhs, rhs}, origin_) : p_.make(op, Type::Bool, {rhs, lhs}, origin_);
    }
    return kNoNode;
  }

  // ~fpow(a, 1.0) -> a, ~fpow(a, 2.0) -> a*a, ~fpow(a, 4.0) -> (a*a)*(a*a), ~fpow(2.0, a) -> fexp2(a).
  uint32_t power(uint32_t x, uint32_t y) {
    if (p_.is_const(x) && p_.value(x) == 2.0f) return p_.make(Op::Exp2, Type::F32, {y}, origin_);
    if (!p_.is_const(y)) return kNoNode;
    if (p_.value(y) == 1.0f) return x;
    if (p_.value(y) == 2.0f) return make(Op::Mul, x, x);
    if (p_.value(y) == 4.0f) {
      const uint32_t sq = make(Op::Mul, x, x);
      return make(Op::Mul, sq, sq);
    }
    return kNoNode;
  }

  Pool& p_;
  uint32_t origin_ = 0;  // the old node whose attributes what a rule makes takes
};

// The rewritten pool as a Graph, in program order: each old node's replacement is emitted
// where the old node stood, after what it reads.
class Emitter {
 public:
  Emitter(const Program& program, const Pool& pool) : old_(program.graph), pool_(pool), b_(graph) {
    graph.strings = old_.strings;
    graph.files = old_.files;
    emitted_.assign(pool.size(), kNoNode);
    visiting_.assign(pool.size(), 0);
  }

  NodeId emit(uint32_t id) {
    id = pool_.resolve(id);
    if (emitted_[id] != kNoNode) return emitted_[id];
    std::vector<std::pair<uint32_t, bool>> stack{{id, false}};
    while (!stack.empty()) {
      auto [n, ready] = stack.back();
      stack.pop_back();
      if (emitted_[n] != kNoNode || (!ready && visiting_[n])) continue;
      const Pool::PNode& pn = pool_.node(n);
      const Node& origin = old_[pn.origin];
      if (!ready) {
        visiting_[n] = 1;  // each node expands once: a DAG walked as a tree grows exponentially
        stack.push_back({n, true});
        for (int i = pn.num_args - 1; i >= 0; --i) stack.push_back({pool_.arg(n, i), false});
        continue;
      }
      b_.loc = origin.loc;
      b_.name = old_.name_of(pn.origin);
      b_.loop = origin.loop;
      b_.blackbox = origin.blackbox;
      b_.guard = kNoNode;  // set by set_guards: a guard may be a later node, even one reading this
      NodeId a[3] = {kNoNode, kNoNode, kNoNode};
      for (int i = 0; i < pn.num_args; ++i) a[i] = emitted_[pool_.arg(n, i)];
      NodeId r;
      if (pn.num_args == 0) r = b_.make(pn.op, pn.type, {}, pn.imm);
      else if (pn.num_args == 1) r = b_.make(pn.op, pn.type, {a[0]}, pn.imm);
      else if (pn.num_args == 2) r = b_.make(pn.op, pn.type, {a[0], a[1]}, pn.imm);
      else r = b_.make(pn.op, pn.type, {a[0], a[1], a[2]}, pn.imm);
      emitted_[n] = r;
      order_.push_back(n);
    }
    return emitted_[id];
  }

  // Each emitted node gets its origin's guard (emitted too, if need be); nodes merged from
  // origins with different guards get none, as GraphBuilder merges them.
  void set_guards() {
    std::vector<char> set(graph.size(), 0);
    for (size_t k = 0; k < order_.size(); ++k) {
      const uint32_t n = order_[k];
      const NodeId g = old_[pool_.node(n).origin].guard;
      const NodeId r = emitted_[n];
      const NodeId guard = g == kNoNode ? kNoNode : emit(g);
      if (set.size() < graph.size()) set.resize(graph.size(), 0);
      if (!set[r]) graph[r].guard = guard;
      else if (graph[r].guard != guard) graph[r].guard = kNoNode;
      set[r] = 1;
    }
  }

  Graph graph;

 private:
  const Graph& old_;
  const Pool& pool_;
  GraphBuilder b_;
  std::vector<NodeId> emitted_;
  std::vector<char> visiting_;
  std::vector<uint32_t> order_;  // pool nodes in the order they were emitted
};

// NIR's optimisation loop runs the algebraic rules until they change nothing; a bound keeps
// a pathological graph from running long (each round only moves constants and factors).
constexpr int kMaxRounds = 16;

}  // namespace

size_t apply_mesa_fp_rules(Program& p) {
  Pool pool(p);
  Rules rules(pool);
  size_t rewritten = 0;
  for (int round = 0; round < kMaxRounds; ++round) {
    // nir_opt_algebraic visits a function's instructions last to first, then what its
    // replacements made, so a sum's readers are rewritten before the sum itself.
    std::deque<uint32_t> work;
    for (uint32_t id = pool.size(); id-- > 0;)
      if (pool.resolve(id) == id && pool.uses(id) > 0) work.push_back(id);
    size_t changed = 0;
    const size_t budget = 8 * size_t(pool.size());  // a safety net: each rule moves constants one way
    while (!work.empty() && changed < budget) {
      const uint32_t id = work.front();
      work.pop_front();
      if (pool.resolve(id) != id || pool.uses(id) == 0) continue;
      const uint32_t first_new = pool.size();
      const uint32_t r = rules.apply(id);
      if (r == kNoNode || pool.resolve(r) == id) continue;
      pool.replace(id, r);
      ++changed;
      for (uint32_t n = pool.size(); n-- > first_new;) work.push_back(n);
    }
    rewritten += changed;
    pool.count_uses();
    if (changed == 0) break;
  }

  Emitter out(p, pool);
  const Graph& old = p.graph;
  std::vector<NodeId> map(old.size(), kNoNode);
  for (NodeId id = 0; id < old.size(); ++id) map[id] = out.emit(id);
  out.set_guards();
  auto re = [&](NodeId id) { return id == kNoNode ? kNoNode : map[id]; };
  for_each_held_id(p, [&](NodeId& id) { id = re(id); });
  p.graph = std::move(out.graph);
  return rewritten;
}

}  // namespace st
