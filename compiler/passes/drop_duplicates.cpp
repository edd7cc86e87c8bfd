#include "compiler/passes/drop_duplicates.h"

#include <array>
#include <unordered_map>
#include <unordered_set>

namespace st {
namespace {

bool is_commutative(Op op) {
  switch (op) {
    case Op::Add: case Op::Mul: case Op::Min: case Op::Max: case Op::Eq: case Op::Ne:
    case Op::And: case Op::Or: case Op::Xor: case Op::BitAnd: case Op::BitOr: case Op::BitXor:
      return true;
    default:
      return false;
  }
}

struct CanonicalKey {
  Op op;
  Type type;
  uint32_t imm;
  std::array<NodeId, 3> args;
  bool operator==(const CanonicalKey&) const = default;
};
struct CanonicalKeyHash {
  size_t operator()(const CanonicalKey& k) const {
    uint64_t h = 1469598103934665603ull;
    auto mix = [&](uint64_t v) { h = (h ^ v) * 1099511628211ull; };
    mix(static_cast<uint64_t>(k.op) | (static_cast<uint64_t>(k.type) << 8));
    mix(k.imm);
    for (NodeId a : k.args) mix(a);
    return static_cast<size_t>(h);
  }
};

// Maps every node to the representative of its class of equal values. Operands are mapped
// first (program order), so a+b and b+a built on equal-but-distinct operands also meet.
std::vector<NodeId> canonical_nodes(const Graph& g) {
  std::vector<NodeId> rep(g.size());
  std::unordered_map<CanonicalKey, NodeId, CanonicalKeyHash> table;
  table.reserve(g.size());
  for (NodeId id = 0; id < g.size(); ++id) {
    const Node& n = g[id];
    CanonicalKey key{n.op, n.type, n.imm, {kNoNode, kNoNode, kNoNode}};
    for (int k = 0; k < n.num_args; ++k) key.args[static_cast<size_t>(k)] = rep[n.arg(k)];
    if (n.op == Op::Select && key.args[1] == key.args[2]) {
      rep[id] = key.args[1];
      continue;
    }
    if (is_commutative(n.op) && key.args[1] < key.args[0]) std::swap(key.args[0], key.args[1]);
    auto [it, inserted] = table.emplace(key, id);
    rep[id] = it->second;
  }
  return rep;
}

}  // namespace

PassOutcome drop_duplicates(Program& program) {
  const std::vector<NodeId> rep = canonical_nodes(program.graph);
  std::unordered_set<NodeId> seen;
  seen.reserve(program.trace.size());
  size_t same_node = 0;
  std::unordered_set<NodeId> ids;
  PassOutcome out;
  out.removed = filter_trace(program, [&](NodeId id) {
    if (!ids.insert(id).second) ++same_node;
    return seen.insert(rep[id]).second;
  });
  out.note = (program.builder_merged ? std::to_string(program.builder_merged) + " merged by hash-consing while lowering; "
                                      : std::string("hash-consing merges not recorded by the front end; ")) +
             std::to_string(same_node) + " listed twice, " + std::to_string(out.removed - same_node) +
             " equal up to operand order or Select(c,a,a)";
  return out;
}

}  // namespace st
