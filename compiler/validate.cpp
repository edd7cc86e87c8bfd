#include "compiler/validate.h"

#include <algorithm>

namespace st {
namespace {

class Validator {
 public:
  explicit Validator(const Program& p) : p_(p), g_(p.graph) {}

  std::vector<std::string> run() {
    for (NodeId id = 0; id < g_.size(); ++id) node(id);
    outputs();
    trace();
    loops();
    blackboxes();
    return std::move(problems_);
  }

 private:
  void fail(std::string what) { problems_.push_back(std::move(what)); }
  std::string at(NodeId id) const { return "node " + std::to_string(id) + " (" + std::string(op_name(g_[id].op)) + ")"; }
  // A reference from elsewhere in the program: a node, or kNoNode where allowed.
  bool valid_ref(NodeId ref, bool none_allowed) const { return ref < g_.size() || (none_allowed && ref == kNoNode); }
  Type type_of(NodeId id) const { return g_[id].type; }

  void node(NodeId id) {
    const Node& n = g_[id];
    if (n.num_args != op_arity(n.op)) {
      fail(at(id) + ": " + std::to_string(n.num_args) + " arguments, the op takes " + std::to_string(op_arity(n.op)));
      return;
    }
    for (int a = 0; a < 3; ++a) {
      const NodeId arg = n.arg(a);
      if (a >= n.num_args) {
        if (arg != kNoNode) fail(at(id) + ": unused argument slot " + std::to_string(a) + " holds node " + std::to_string(arg));
      } else if (arg >= id) {
        fail(at(id) + ": argument " + std::to_string(a) + " is node " + std::to_string(arg) + ", not an earlier one");
        return;
      }
    }
    types(id);
    if (n.name >= g_.strings.size()) fail(at(id) + ": name index " + std::to_string(n.name) + " out of range");
    if (n.loop.loop < -1 || n.loop.loop >= int32_t(p_.loops.size()))
      fail(at(id) + ": loop " + std::to_string(n.loop.loop) + " out of range");
    if (n.blackbox < -1 || n.blackbox >= int32_t(p_.blackbox_calls.size()))
      fail(at(id) + ": black-box call " + std::to_string(n.blackbox) + " out of range");
    if (n.guard != kNoNode && (n.guard >= g_.size() || type_of(n.guard) != Type::Bool))
      fail(at(id) + ": guard " + std::to_string(n.guard) + " is not a bool node");
  }

  void types(NodeId id) {
    const Node& n = g_[id];
    auto arg_type = [&](int a) { return type_of(n.arg(a)); };
    auto expect = [&](bool ok, const char* rule) {
      if (!ok) fail(at(id) + ": " + rule);
    };
    const bool integer = n.type == Type::I32 || n.type == Type::U32;
    switch (n.op) {
      case Op::Const:
        break;
      case Op::Input:
        if (n.imm >= p_.inputs.size()) fail(at(id) + ": input slot " + std::to_string(n.imm) + " out of range");
        else expect(p_.inputs[n.imm].type == n.type, "type differs from its input slot's");
        break;
      case Op::Add: case Op::Sub: case Op::Mul: case Op::Div: case Op::Mod: case Op::Min: case Op::Max:
        expect(n.type != Type::Bool && arg_type(0) == n.type && arg_type(1) == n.type,
               "arithmetic needs number operands of the result's type");
        break;
      case Op::Neg: case Op::Abs: case Op::Sign:
        expect(n.type != Type::Bool && arg_type(0) == n.type, "arithmetic needs number operands of the result's type");
        break;
      case Op::BitAnd: case Op::BitOr: case Op::BitXor:
        expect(integer && arg_type(0) == n.type && arg_type(1) == n.type, "bit operations need integer operands of the result's type");
        break;
      case Op::BitNot:
        expect(integer && arg_type(0) == n.type, "bit operations need integer operands of the result's type");
        break;
      case Op::Shl: case Op::Shr:
        expect(integer && arg_type(0) == n.type && (arg_type(1) == Type::I32 || arg_type(1) == Type::U32),
               "shifts need an integer value of the result's type and an integer count");
        break;
      case Op::Lt: case Op::Le: case Op::Gt: case Op::Ge: case Op::Eq: case Op::Ne:
        expect(n.type == Type::Bool && arg_type(0) == arg_type(1), "comparisons take operands of one type and give bool");
        break;
      case Op::And: case Op::Or: case Op::Xor:
        expect(n.type == Type::Bool && arg_type(0) == Type::Bool && arg_type(1) == Type::Bool, "logic is on bools");
        break;
      case Op::Not:
        expect(n.type == Type::Bool && arg_type(0) == Type::Bool, "logic is on bools");
        break;
      case Op::Select:
        expect(arg_type(0) == Type::Bool && arg_type(1) == n.type && arg_type(2) == n.type,
               "select takes a bool and two values of the result's type");
        break;
      case Op::Convert: case Op::Bitcast:
        break;
      case Op::IsNan: case Op::IsInf:
        expect(n.type == Type::Bool && arg_type(0) == Type::F32, "predicates take a float and give bool");
        break;
      case Op::Texture:
        expect(n.type == Type::F32 && arg_type(0) == Type::F32 && arg_type(1) == Type::F32 && arg_type(2) == Type::F32,
               "texture lookups take and give floats");
        if (std::find(p_.textures_used.begin(), p_.textures_used.end(), texture_channel(n.imm)) == p_.textures_used.end())
          fail(at(id) + ": reads iChannel" + std::to_string(texture_channel(n.imm)) + ", missing from textures_used");
        break;
      default:  // the float functions (Floor ... Atanh, Pow, Atan2)
        expect(n.type == Type::F32 && arg_type(0) == Type::F32 && (n.num_args < 2 || arg_type(1) == Type::F32),
               "float functions take and give floats");
    }
  }

  void outputs() {
    if (p_.outputs.empty() || p_.outputs[0].name != "fragColor" || p_.outputs[0].components.size() != 4)
      fail("outputs[0] is not fragColor with 4 components");
    for (const Output& o : p_.outputs)
      for (NodeId c : o.components)
        if (!valid_ref(c, false)) fail("output " + o.name + ": component is node " + std::to_string(c) + ", out of range");
  }

  // A node may be traced twice: emulation turns a channel v into select(guard, v, 0), which
  // can be a node already traced (the lowering's own merge of v).
  void trace() {
    for (NodeId t : p_.trace)
      if (!valid_ref(t, false)) fail("trace channel node " + std::to_string(t) + " out of range");
  }

  void loops() {
    for (size_t l = 0; l < p_.loops.size(); ++l) {
      const LoopInfo& loop = p_.loops[l];
      const std::string name = "loop " + std::to_string(l);
      if (loop.parent < -1 || loop.parent >= int32_t(l)) fail(name + ": parent " + std::to_string(loop.parent) + " is not an earlier loop");
      if (loop.active.size() != size_t(loop.iterations))
        fail(name + ": " + std::to_string(loop.active.size()) + " active masks for " + std::to_string(loop.iterations) + " iterations");
      for (NodeId a : loop.active)
        if (!valid_ref(a, true) || (a != kNoNode && type_of(a) != Type::Bool)) fail(name + ": an active mask is not a bool node");
      // Lowering leaves kNoNode where a carried value was dead or constant (loop_classes.cpp).
      for (const CarriedValue& v : loop.carried) {
        if (!valid_ref(v.before, true)) fail(name + ", carried " + v.name + ": value before the loop out of range");
        if (v.after.size() != size_t(loop.iterations)) fail(name + ", carried " + v.name + ": not one value per iteration");
        for (NodeId a : v.after)
          if (!valid_ref(a, true)) fail(name + ", carried " + v.name + ": a value out of range");
      }
    }
  }

  void blackboxes() {
    for (const BlackBoxCall& b : p_.blackbox_calls)
      for (NodeId r : b.returns)
        if (!valid_ref(r, true)) fail("black-box call " + b.function + ": a returned value out of range");
    for (int channel : p_.textures_used)
      if (channel < 0 || channel > 3) fail("textures_used holds channel " + std::to_string(channel));
  }

  const Program& p_;
  const Graph& g_;
  std::vector<std::string> problems_;
};

}  // namespace

std::vector<std::string> validate(const Program& program) { return Validator(program).run(); }

}  // namespace st
