#include "compiler/ir.h"

#include <bit>

#include "compiler/scalar_ops.h"

namespace st {

std::string_view type_name(Type t) {
  switch (t) {
    case Type::F32: return "f32";
    case Type::I32: return "i32";
    case Type::U32: return "u32";
    case Type::Bool: return "bool";
  }
  return "?";
}

std::string_view op_name(Op op) {
  static constexpr std::string_view kNames[] = {
#define ST_OP_NAME(name, arity) #name,
      ST_FOR_EACH_OP(ST_OP_NAME)
#undef ST_OP_NAME
  };
  static_assert(std::size(kNames) == kOpCount);
  return kNames[static_cast<int>(op)];
}

int op_arity(Op op) {
  static constexpr int kArity[] = {
#define ST_OP_ARITY(name, arity) arity,
      ST_FOR_EACH_OP(ST_OP_ARITY)
#undef ST_OP_ARITY
  };
  return kArity[static_cast<int>(op)];
}

uint32_t Graph::intern(std::string_view s) {
  if (s.empty()) return 0;
  // Names repeat a lot (every unrolled iteration); a linear scan from the back finds
  // recent ones quickly, and the lowering keeps its own cache for the rest.
  for (size_t i = strings.size(); i-- > 1;) {
    if (strings[i] == s) return static_cast<uint32_t>(i);
    if (strings.size() - i > 64) break;
  }
  strings.emplace_back(s);
  return static_cast<uint32_t>(strings.size() - 1);
}

const Output* Program::find_output(std::string_view name) const {
  for (const Output& o : outputs)
    if (o.name == name) return &o;
  return nullptr;
}

int Program::find_input(std::string_view name, int component) const {
  for (size_t i = 0; i < inputs.size(); ++i)
    if (inputs[i].name == name && inputs[i].component == component) return static_cast<int>(i);
  return -1;
}

size_t GraphBuilder::KeyHash::operator()(const Key& k) const {
  uint64_t h = 1469598103934665603ull;
  auto mix = [&](uint64_t v) { h = (h ^ v) * 1099511628211ull; };
  mix(static_cast<uint64_t>(k.op) | (static_cast<uint64_t>(k.type) << 8));
  mix(k.imm);
  for (NodeId a : k.args) mix(a);
  return static_cast<size_t>(h);
}

GraphBuilder::GraphBuilder(Graph& graph) : g_(graph) {
  for (NodeId id = 0; id < g_.nodes.size(); ++id) {
    const Node& n = g_.nodes[id];
    table_.emplace(Key{n.op, n.type, n.imm, n.args}, id);
  }
}

NodeId GraphBuilder::constant_f32(float v) {
  return make(Op::Const, Type::F32, {}, std::bit_cast<uint32_t>(v));
}
NodeId GraphBuilder::constant_i32(int32_t v) {
  return make(Op::Const, Type::I32, {}, static_cast<uint32_t>(v));
}
NodeId GraphBuilder::constant_u32(uint32_t v) { return make(Op::Const, Type::U32, {}, v); }
NodeId GraphBuilder::constant_bool(bool v) { return make(Op::Const, Type::Bool, {}, v ? 1u : 0u); }
NodeId GraphBuilder::input(uint32_t slot, Type type) { return make(Op::Input, type, {}, slot); }

NodeId GraphBuilder::make(Op op, Type type, std::initializer_list<NodeId> args, uint32_t imm) {
  Node n;
  n.op = op;
  n.type = type;
  n.imm = imm;
  n.num_args = static_cast<uint8_t>(args.size());
  int i = 0;
  for (NodeId a : args) n.args[static_cast<size_t>(i++)] = a;

  if (fold_constants && op != Op::Texture && op != Op::Const && op != Op::Input && n.num_args > 0) {
    bool all_const = true;
    for (int k = 0; k < n.num_args; ++k) all_const &= g_[n.arg(k)].op == Op::Const;
    if (all_const) {
      Value v[3];
      for (int k = 0; k < n.num_args; ++k) v[k] = Value{g_[n.arg(k)].imm};
      Value r = eval_op(op, type, operand_type(g_, n), v[0], v[1], v[2]);
      return make(Op::Const, type, {}, r.bits);
    }
  }
  return add(n);
}

NodeId GraphBuilder::add(Node n) {
  Key key{n.op, n.type, n.imm, n.args};
  auto it = table_.find(key);
  if (it != table_.end()) {
    ++merged_;
    Node& existing = g_[it->second];
    if (existing.guard != guard) existing.guard = kNoNode;
    return it->second;
  }
  n.loc = loc;
  n.name = g_.intern(name);
  n.loop = loop;
  n.blackbox = blackbox;
  n.guard = guard;
  NodeId id = static_cast<NodeId>(g_.nodes.size());
  g_.nodes.push_back(n);
  table_.emplace(key, id);
  return id;
}

}  // namespace st
