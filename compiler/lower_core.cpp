// Lowering infrastructure: node creation with simplification and the node budget,
// execution masks, variables and scopes, global declarations, function inlining and the
// entry point.
#include <algorithm>

#include "compiler/lowering.h"
#include "compiler/parser.h"
#include "compiler/shader_inputs.h"

namespace st {

Lowerer::Lowerer(const TranslationUnit& tu, DiagnosticSink& diags, const CompileOptions& options, Program& program)
    : tu_(tu), diags_(diags), options_(options), program_(program), builder_(program.graph) {
  used_.assign(tu.functions.size(), false);
  for (const BlackBoxPragma& b : tu.blackboxes) blackbox_names_.insert(b.function);
  mask_ = cb(true);
}

// ---- nodes -------------------------------------------------------------------------

NodeId Lowerer::mk(Op op, Type type, std::initializer_list<NodeId> args, uint32_t imm) {
  size_t before = g().size();
  NodeId id = builder_.make(op, type, args, imm);
  Node& n = g()[id];
  if (id >= before) {
    if (g().size() > options_.node_budget)
      diags_.fatal(builder_.loc, std::string("program too large: more than ") + std::to_string(options_.node_budget) +
                                     " graph nodes after unrolling and inlining (node budget; reduce loop counts)");
    if (n.op == Op::Const) n.guard = kNoNode;
  } else if (n.guard == kNoNode && n.op != Op::Const && op != Op::Select && op != Op::And && op != Op::Or) {
    widen_guards(id);
  }
  return id;
}

// A node now needed everywhere makes its operands needed everywhere too.
void Lowerer::widen_guards(NodeId id) {
  std::vector<NodeId> stack{id};
  while (!stack.empty()) {
    NodeId n = stack.back();
    stack.pop_back();
    const Node& node = g()[n];
    for (int i = 0; i < node.num_args; ++i) {
      Node& a = g()[node.arg(i)];
      if (a.guard != kNoNode) {
        a.guard = kNoNode;
        stack.push_back(node.arg(i));
      }
    }
  }
}

NodeId Lowerer::cf(float v) { return mk(Op::Const, Type::F32, {}, std::bit_cast<uint32_t>(v)); }
NodeId Lowerer::ci(int32_t v) { return mk(Op::Const, Type::I32, {}, static_cast<uint32_t>(v)); }
NodeId Lowerer::cu(uint32_t v) { return mk(Op::Const, Type::U32, {}, v); }
NodeId Lowerer::cb(bool v) { return mk(Op::Const, Type::Bool, {}, v ? 1u : 0u); }
NodeId Lowerer::zero_of(Base b) {
  switch (b) {
    case Base::Bool: return cb(false);
    case Base::Int:
    case Base::Sampler: return ci(0);
    case Base::Uint: return cu(0);
    default: return cf(0.0f);
  }
}
NodeId Lowerer::one_of(Base b) {
  switch (b) {
    case Base::Bool: return cb(true);
    case Base::Int: return ci(1);
    case Base::Uint: return cu(1);
    default: return cf(1.0f);
  }
}

NodeId Lowerer::and_(NodeId a, NodeId b) {
  if (is_true(a) || a == b) return b;
  if (is_true(b)) return a;
  if (is_false(a)) return a;
  if (is_false(b)) return b;
  return unguarded(Op::And, a, b);
}
NodeId Lowerer::or_(NodeId a, NodeId b) {
  if (is_false(a) || a == b) return b;
  if (is_false(b)) return a;
  if (is_true(a)) return a;
  if (is_true(b)) return b;
  return unguarded(Op::Or, a, b);
}
NodeId Lowerer::not_(NodeId a) {
  if (g()[a].op == Op::Not) return g()[a].arg(0);
  return unguarded(Op::Not, a, kNoNode);
}

// Mask arithmetic is needed by lanes outside the current mask too (it is how they find
// out they are outside), so these nodes never get a guard.
NodeId Lowerer::unguarded(Op op, NodeId a, NodeId b) {
  NodeId saved = builder_.guard;
  builder_.guard = kNoNode;
  NodeId r = b == kNoNode ? mk(op, Type::Bool, {a}) : mk(op, Type::Bool, {std::min(a, b), std::max(a, b)});
  builder_.guard = saved;
  return r;
}
NodeId Lowerer::select_(NodeId c, NodeId a, NodeId b) {
  if (is_const(c)) return g()[c].imm ? a : b;
  if (a == b) return a;
  return mk(Op::Select, g()[a].type, {c, a, b});
}
NodeId Lowerer::merge_(NodeId c, NodeId a, NodeId b) {
  if (is_const(c)) return g()[c].imm ? a : b;
  if (a == b) return a;
  NodeId saved = builder_.guard;
  builder_.guard = kNoNode;
  NodeId r = mk(Op::Select, g()[a].type, {c, a, b});
  builder_.guard = saved;
  return r;
}

void Lowerer::set_mask(NodeId m) {
  mask_ = m;
  builder_.guard = is_true(m) ? kNoNode : m;
}

// ---- types and values --------------------------------------------------------------

TypeDesc Lowerer::resolve_type(const TypeSpec& ts, bool allow_unsized) {
  TypeDesc t;
  if (auto b = types_.builtin(ts.name)) {
    t = *b;
  } else {
    int sid = types_.find_struct(ts.name);
    if (sid < 0) {
      diags_.error(ts.loc, "unknown type '" + ts.name + "'");
      return TypeDesc::error();
    }
    t.base = Base::Struct;
    t.struct_id = sid;
  }
  if (ts.is_array) {
    if (!ts.array_size) {
      if (!allow_unsized) {
        diags_.error(ts.loc, "array size missing");
        return TypeDesc::error();
      }
      t.array = -1;  // filled from the initializer
    } else {
      int n = const_int(*ts.array_size, "array size");
      if (n <= 0) return TypeDesc::error();
      t.array = n;
    }
  }
  return t;
}

int Lowerer::const_int(const Expr& e, const char* what) {
  RValue v = lower(e);
  if (!v.ok()) return -1;
  if (!v.type.is_scalar() || !v.type.is_integer()) {
    diags_.error(e.loc, std::string(what) + " must be an integer, found '" + tname(v.type) + "'");
    return -1;
  }
  if (!is_const(v.s[0])) {
    diags_.error(e.loc, std::string(what) + " must be a constant expression");
    return -1;
  }
  int64_t n = v.type.base == Base::Int ? int64_t(int32_t(g()[v.s[0]].imm)) : int64_t(g()[v.s[0]].imm);
  if (n <= 0 || n > (1 << 20)) {
    diags_.error(e.loc, std::string(what) + std::string(" must be between 1 and ") + std::to_string(1 << 20) + ", found " +
                            std::to_string(n));
    return -1;
  }
  return int(n);
}

RValue Lowerer::zero_value(const TypeDesc& t) {
  RValue v{t, {}};
  int n = types_.slot_count(t);
  v.s.reserve(size_t(n));
  for (int i = 0; i < n; ++i) v.s.push_back(zero_of(types_.slot_base(t, i)));
  return v;
}

RValue Lowerer::slice(const RValue& v, int first, const TypeDesc& t) const {
  RValue r{t, {}};
  int n = types_.slot_count(t);
  r.s.assign(v.s.begin() + first, v.s.begin() + first + n);
  return r;
}

void Lowerer::name_new_nodes(const std::vector<NodeId>& nodes, size_t first_new, const std::string& var,
                             const TypeDesc& t, const std::vector<int>* slots) {
  if (var.empty()) return;
  for (size_t k = 0; k < nodes.size(); ++k) {
    NodeId n = nodes[k];
    if (n == kNoNode || n < first_new) continue;
    Node& node = g()[n];
    if (node.name != 0 || node.op == Op::Const || node.op == Op::Input) continue;
    int slot = slots ? (*slots)[k] : int(k);
    node.name = g().intern(var + types_.slot_suffix(t, slot));
  }
}

// ---- variables and scopes ----------------------------------------------------------

void Lowerer::push_scope() {
  scopes_.emplace_back();
  scope_var_base_.push_back(vars_.size());
  scope_mask_.push_back(mask_);
}

void Lowerer::pop_scope() {
  size_t base = scope_var_base_.back();
  scope_var_base_.pop_back();
  scope_mask_.pop_back();
  scopes_.pop_back();
  vars_.resize(base);
}

int Lowerer::declare(Variable v, SourceLoc loc) {
  auto& scope = scopes_.back();
  if (!v.name.empty()) {
    if (scope.count(v.name)) {
      diags_.error(loc, "redefinition of '" + v.name + "'");
      return -1;
    }
  }
  v.loc = loc;
  v.scope = scopes_.size() - 1;
  vars_.push_back(std::move(v));
  int id = int(vars_.size() - 1);
  if (!vars_.back().name.empty()) scope[vars_.back().name] = id;
  return id;
}

int Lowerer::lookup(const std::string& name) const {
  size_t base = frames_.empty() ? 1 : frames_.back().scope_base;
  for (size_t i = scopes_.size(); i-- > std::max<size_t>(base, 1);) {
    auto it = scopes_[i].find(name);
    if (it != scopes_[i].end()) return it->second;
  }
  auto it = scopes_[0].find(name);
  return it == scopes_[0].end() ? -1 : it->second;
}

std::vector<std::string> Lowerer::visible_names() const {
  std::vector<std::string> names;
  size_t base = frames_.empty() ? 1 : frames_.back().scope_base;
  for (size_t i = 0; i < scopes_.size(); ++i) {
    if (i != 0 && i < base) continue;
    for (const auto& [n, id] : scopes_[i]) names.push_back(n);
  }
  return names;
}

NodeId Lowerer::input_node(Variable& v, int slot) {
  if (v.slots[size_t(slot)] != kNoNode) return v.slots[size_t(slot)];
  std::string name = v.input_name;
  int comp = slot;
  if (v.type.is_array()) {
    int per = types_.slot_count(v.type.element());
    name += std::string("[") + std::to_string(slot / per) + "]";
    comp = slot % per;
  }
  const Type type = ir_type(types_.slot_base(v.type, slot));
  const NodeId n = input_leaf(name, comp, v.input_kind, type,
                              name + types_.slot_suffix(v.type.is_array() ? v.type.element() : v.type, comp));
  v.slots[size_t(slot)] = n;
  return n;
}

NodeId Lowerer::input_leaf(const std::string& name, int component, InputKind kind, Type type,
                           const std::string& node_name) {
  const std::string key = name + "#" + std::to_string(component);
  auto it = input_slots_.find(key);
  uint32_t index;
  if (it == input_slots_.end()) {
    index = uint32_t(program_.inputs.size());
    InputSlot is;
    is.name = name;
    is.component = component;
    is.kind = kind;
    is.type = type;
    program_.inputs.push_back(is);
    input_slots_[key] = int(index);
  } else {
    index = uint32_t(it->second);
  }
  // Inputs belong to no branch, loop or black box.
  const NodeId saved_guard = builder_.guard;
  const LoopContext saved_loop = builder_.loop;
  const int32_t saved_bb = builder_.blackbox;
  const std::string saved_name = builder_.name;
  builder_.guard = kNoNode;
  builder_.loop = {};
  builder_.blackbox = -1;
  builder_.name = node_name;
  const NodeId n = builder_.input(index, type);
  g()[n].guard = kNoNode;
  builder_.guard = saved_guard;
  builder_.loop = saved_loop;
  builder_.blackbox = saved_bb;
  builder_.name = saved_name;
  return n;
}

RValue Lowerer::read_var(int var) {
  Variable& v = vars_[size_t(var)];
  if (v.kind == VarKind::Input)
    for (size_t i = 0; i < v.slots.size(); ++i) input_node(v, int(i));
  return RValue{v.type, v.slots};
}

std::string Lowerer::var_display_name(const LValue& lv, int) const { return vars_[size_t(lv.var)].name; }

void Lowerer::store(const LValue& lv, const RValue& value, SourceLoc loc) {
  if (!lv.ok() || !value.ok()) return;
  Variable& v = vars_[size_t(lv.var)];
  at(loc);
  size_t first_new = 0;  // unnamed right-hand-side values take the variable's name too
  bool scope_level = !v.escapes && v.scope < scope_mask_.size() && scope_mask_[v.scope] == mask_;
  NodeId mask = scope_level ? cb(true) : mask_;
  for (const LValue::Alt& alt : lv.alts) {
    NodeId cond = alt.cond == kNoNode ? mask : and_(mask, alt.cond);
    for (size_t k = 0; k < alt.slots.size() && k < value.s.size(); ++k) {
      NodeId& slot = v.slots[size_t(alt.slots[k])];
      slot = is_true(cond) ? value.s[k] : merge_(cond, value.s[k], slot);
      if (v.precise) program_.precise_values.push_back(slot);
    }
  }
  // Name what this assignment computed after the variable it lands in ("col.x").
  for (const LValue::Alt& alt : lv.alts) {
    std::vector<NodeId> nodes;
    for (int s : alt.slots) nodes.push_back(v.slots[size_t(s)]);
    name_new_nodes(nodes, 0, v.name, v.type, &alt.slots);
    // Values computed by the right-hand side keep the variable's name too.
    name_new_nodes(value.s, first_new, v.name, v.type, &alt.slots);
  }
  name_statement_temporaries(v.name);
}

void Lowerer::name_statement_temporaries(const std::string& var) {
  if (var.empty() || var.rfind("__", 0) == 0) return;
  uint32_t name = 0;
  for (size_t id = stmt_first_node_; id < g().size(); ++id) {
    Node& n = g()[NodeId(id)];
    // Bool temporaries are mostly masks; they keep no name rather than a misleading one.
    if (n.name != 0 || n.op == Op::Const || n.op == Op::Input || n.type == Type::Bool) continue;
    if (!name) name = g().intern(var);
    n.name = name;
  }
  stmt_first_node_ = g().size();
}

RValue Lowerer::load(const LValue& lv) {
  if (!lv.ok()) return error_value();
  Variable& v = vars_[size_t(lv.var)];
  if (v.kind == VarKind::Input)
    for (const auto& alt : lv.alts)
      for (int s : alt.slots) input_node(v, s);
  RValue r{lv.type, {}};
  const LValue::Alt& last = lv.alts.back();
  for (int s : last.slots) r.s.push_back(v.slots[size_t(s)]);
  for (size_t a = lv.alts.size() - 1; a-- > 0;) {
    const LValue::Alt& alt = lv.alts[a];
    for (size_t k = 0; k < r.s.size(); ++k) r.s[k] = select_(alt.cond, v.slots[size_t(alt.slots[k])], r.s[k]);
  }
  return r;
}

// ---- globals -----------------------------------------------------------------------

// A declaration that failed still declares its name, with the error type, so that its
// uses do not each report "undeclared identifier" again.
void Lowerer::declare_poisoned(const std::string& name, SourceLoc loc) {
  Variable v;
  v.name = name;
  v.type = TypeDesc::error();
  v.read_only = true;
  declare(std::move(v), loc);
}

void Lowerer::declare_builtin_uniforms() {
  auto uniform = [&](const char* name, TypeDesc t) {
    Variable v;
    v.name = name;
    v.input_name = name;
    v.type = t;
    v.kind = VarKind::Input;
    v.input_kind = InputKind::Uniform;
    v.read_only = true;
    v.slots.assign(size_t(types_.slot_count(t)), kNoNode);
    declare(std::move(v), {});
  };
  uniform("iResolution", TypeDesc::vec(Base::Float, 3));
  uniform("iTime", TypeDesc::scalar(Base::Float));
  uniform("iTimeDelta", TypeDesc::scalar(Base::Float));
  uniform("iFrame", TypeDesc::scalar(Base::Int));
  uniform("iMouse", TypeDesc::vec(Base::Float, 4));
  TypeDesc cres = TypeDesc::vec(Base::Float, 3);
  cres.array = 4;
  uniform("iChannelResolution", cres);
  for (int c = 0; c < 4; ++c) {
    Variable v;
    v.name = std::string("iChannel") + std::to_string(c);
    v.type = TypeDesc::scalar(Base::Sampler);
    v.kind = VarKind::Const;
    v.read_only = true;
    v.slots = {ci(c)};
    declare(std::move(v), {});
  }
}

void Lowerer::lower_global_variable(const Stmt& decl) {
  at(decl.loc);
  TypeDesc base_type = resolve_type(decl.type, true);
  if (!base_type.ok()) return;
  for (const Declarator& d : decl.decls) {
    TypeDesc t = base_type;
    if (d.is_array) {
      if (d.array_size) {
        int n = const_int(*d.array_size, "array size");
        if (n <= 0) continue;
        t.array = n;
      } else {
        t.array = -1;
      }
    }
    if (decl.qualifier == Qualifier::Uniform) {
      int existing = lookup(d.name);
      if (existing >= 0 && vars_[size_t(existing)].kind == VarKind::Input &&
          vars_[size_t(existing)].input_kind == InputKind::Uniform) {
        if (!(vars_[size_t(existing)].type == t))
          diags_.error(d.loc, "uniform '" + d.name + "' must have type '" + tname(vars_[size_t(existing)].type) + "'");
        continue;
      }
      if (existing >= 0 && d.name.rfind("iChannel", 0) == 0 && t.base == Base::Sampler) continue;
      diags_.error(d.loc, "unknown uniform '" + d.name +
                              "': the renderer provides iResolution, iTime, iTimeDelta, iFrame, iMouse, "
                              "iChannel0-3 and iChannelResolution");
      declare_poisoned(d.name, d.loc);
      continue;
    }
    if (decl.qualifier == Qualifier::In) {
      const PerPixelInput* known = find_per_pixel_input(d.name);
      if (!known) {
        std::vector<std::string> names;
        for (const PerPixelInput& p : kPerPixelInputs) names.push_back(p.name);
        std::string hint = closest_name(d.name, names);
        diags_.error(d.loc, "unknown per-pixel input '" + d.name + "'" +
                                (hint.empty() ? "; the renderer provides " + per_pixel_input_names()
                                              : "; did you mean '" + hint + "'?"));
        declare_poisoned(d.name, d.loc);
        continue;
      }
      TypeDesc want =
          known->components == 1 ? TypeDesc::scalar(Base::Float) : TypeDesc::vec(Base::Float, known->components);
      if (!(t == want)) {
        diags_.error(d.loc, "per-pixel input '" + d.name + "' must have type '" + tname(want) + "'");
        continue;
      }
      if (d.init) diags_.error(d.init->loc, "an 'in' variable cannot have an initializer");
      Variable v;
      v.name = d.name;
      v.input_name = d.name;
      v.type = t;
      v.kind = VarKind::Input;
      v.input_kind = InputKind::PerPixel;
      v.read_only = true;
      v.slots.assign(size_t(types_.slot_count(t)), kNoNode);
      declare(std::move(v), d.loc);
      continue;
    }
    if (types_.contains_sampler(t)) {
      diags_.error(d.loc, "sampler variables must be the uniforms iChannel0-3");
      continue;
    }
    RValue init;
    if (d.init) {
      init = lower(*d.init);
      if (!init.ok()) continue;
      if (t.array == -1 && init.type.is_array() && init.type.element() == t.element()) t.array = init.type.array;
      if (!(init.type == t)) {
        diags_.error(d.init->loc, "cannot initialize '" + d.name + "' of type '" + tname(t) + "' with a value of type '" +
                                      tname(init.type) + "'");
        continue;
      }
    } else if (t.array == -1) {
      diags_.error(d.loc, "array size missing");
      continue;
    }
    Variable v;
    v.name = d.name;
    v.type = t;
    if (decl.qualifier == Qualifier::Const) {
      if (!d.init) {
        diags_.error(d.loc, "const variable '" + d.name + "' needs an initializer");
        continue;
      }
      for (NodeId n : init.s)
        if (!is_const(n)) {
          diags_.error(d.init->loc, "initializer of const '" + d.name + "' is not a constant expression");
          break;
        }
      v.kind = VarKind::Const;
      v.read_only = true;
    } else if (decl.qualifier == Qualifier::Out) {
      if (d.init) diags_.error(d.init->loc, "an 'out' variable cannot have an initializer");
      if (!t.is_basic() || t.base != Base::Float) {
        diags_.error(d.loc, "output '" + d.name + "' must be float or a float vector");
        continue;
      }
      v.kind = VarKind::Output;
    } else if (decl.qualifier == Qualifier::InOut) {
      diags_.error(d.loc, "'inout' is only allowed on function parameters");
      continue;
    } else {
      v.kind = VarKind::Global;
    }
    v.slots = d.init && decl.qualifier != Qualifier::Out ? init.s : zero_value(t).s;
    v.precise = decl.precise;
    if (v.precise) program_.precise_values.insert(program_.precise_values.end(), v.slots.begin(), v.slots.end());
    name_new_nodes(v.slots, 0, v.name, t);
    int id = declare(std::move(v), d.loc);
    if (id >= 0 && decl.qualifier == Qualifier::Out) output_vars_.push_back(id);
  }
}

std::string Lowerer::signature_text(const std::string& name, const std::vector<TypeDesc>& args) const {
  std::string s = name + "(";
  for (size_t i = 0; i < args.size(); ++i) s += (i ? ", " : "") + tname(args[i]);
  return s + ")";
}

void Lowerer::register_function(size_t index) {
  const FunctionDecl& fn = tu_.functions[index];
  FunctionSig sig;
  sig.decl = &fn;
  sig.index = index;
  sig.ret = resolve_type(fn.return_type);
  if (!sig.ret.ok()) sig.ok = false;
  if (sig.ret.is_array()) {
    // GLSL ES 3.00 allows array returns; we keep it simple and support it too.
  }
  for (const Param& p : fn.params) {
    TypeDesc t = resolve_type(p.type);
    if (t.base == Base::Void) {
      diags_.error(p.loc, "parameter cannot have type 'void'");
      t = TypeDesc::error();
    }
    if (t.base == Base::Sampler && p.qualifier != Qualifier::In) {
      diags_.error(p.loc, "sampler parameters must be 'in'");
      t = TypeDesc::error();
    }
    if (!t.ok()) sig.ok = false;
    sig.params.push_back(t);
  }
  if (is_builtin_function(fn.name)) {
    diags_.error(fn.loc, "cannot redefine built-in function '" + fn.name + "' (GLSL ES 3.00)");
    return;
  }
  auto& list = functions_[fn.name];
  for (FunctionSig& other : list) {
    if (other.params == sig.params) {
      if (!(other.ret == sig.ret) && sig.ok && other.ok) {
        diags_.error(fn.loc, "'" + signature_text(fn.name, sig.params) + "' redeclared with a different return type");
        return;
      }
      if (other.decl->body && fn.body) {
        diags_.error(fn.loc, "redefinition of '" + signature_text(fn.name, sig.params) + "'");
        return;
      }
      if (fn.body) other = sig;
      return;
    }
  }
  list.push_back(sig);
}

void Lowerer::lower_globals() {
  push_scope();  // scope 0: globals
  declare_builtin_uniforms();
  for (const GlobalItem& item : tu_.items) {
    switch (item.kind) {
      case GlobalItem::Kind::Struct: {
        const StructDecl& sd = tu_.structs[item.index];
        StructInfo info;
        info.name = sd.name;
        bool ok = true;
        for (const StructField& f : sd.fields) {
          TypeDesc t = resolve_type(f.type);
          if (!t.ok()) ok = false;
          if (t.base == Base::Void || t.base == Base::Sampler) {
            diags_.error(f.loc, "struct field '" + f.name + "' cannot have type '" + tname(t) + "'");
            ok = false;
          }
          for (const auto& [n, ft] : info.fields)
            if (n == f.name) {
              diags_.error(f.loc, "duplicate field '" + f.name + "' in struct '" + sd.name + "'");
              ok = false;
            }
          info.fields.emplace_back(f.name, t);
        }
        if (ok) types_.add_struct(std::move(info));
        else types_.add_struct(StructInfo{sd.name, {}, {}, 0});
        break;
      }
      case GlobalItem::Kind::Function: register_function(item.index); break;
      case GlobalItem::Kind::Variable: lower_global_variable(tu_.variables[item.index]); break;
    }
  }
  for (const BlackBoxPragma& b : tu_.blackboxes)
    if (!functions_.count(b.function))
      diags_.error(b.loc, "'#pragma shadetrace blackbox " + b.function + "': no function of that name");
}

// ---- functions ---------------------------------------------------------------------

RValue Lowerer::call_user(const Expr& call, std::vector<FunctionSig*>& candidates) {
  size_t n = call.kids.size();
  std::vector<LValue> lvs(n);
  std::vector<RValue> rvs(n);
  std::vector<bool> has_lv(n, false);
  std::vector<TypeDesc> types(n);
  bool ok = true;
  for (size_t i = 0; i < n; ++i) {
    const Expr& a = *call.kids[i];
    if (is_lvalue_expr(a)) {
      lvs[i] = lower_lvalue(a, false);
      has_lv[i] = true;
      types[i] = lvs[i].type;
      ok &= lvs[i].ok();
    } else {
      rvs[i] = lower(a);
      types[i] = rvs[i].type;
      ok &= rvs[i].ok();
    }
  }
  at(call.loc);
  FunctionSig* sig = nullptr;
  for (FunctionSig* c : candidates)
    if (c->params == types) sig = c;
  if (!ok) return sig ? zero_value(sig->ret) : error_value();
  if (!sig) {
    std::string msg = "no matching function for call to '" + signature_text(call.name, types) + "'";
    std::string cands;
    for (FunctionSig* c : candidates) cands += std::string(cands.empty() ? "" : ", ") + signature_text(call.name, c->params);
    diags_.error(call.loc, msg + "; candidates: " + cands);
    return error_value();
  }
  if (!sig->ok) return error_value();
  const FunctionDecl& fn = *sig->decl;
  std::vector<RValue> in_args(n);
  std::vector<LValue> out_args(n);
  for (size_t i = 0; i < n; ++i) {
    Qualifier q = fn.params[i].qualifier;
    if (q == Qualifier::In) {
      in_args[i] = has_lv[i] ? load(lvs[i]) : rvs[i];
      continue;
    }
    if (!has_lv[i]) {
      diags_.error(call.kids[i]->loc, std::string("argument ") + std::to_string(i + 1) + " of '" + call.name + "' is an '" +
                                          (q == Qualifier::Out ? "out" : "inout") +
                                          "' parameter and needs an assignable variable");
      return zero_value(sig->ret);
    }
    if (vars_[size_t(lvs[i].var)].read_only) {
      diags_.error(call.kids[i]->loc, std::string("argument ") + std::to_string(i + 1) + " of '" + call.name +
                                          "' is written by the call, but '" + vars_[size_t(lvs[i].var)].name +
                                          "' is read-only");
      return zero_value(sig->ret);
    }
    out_args[i] = lvs[i];
    if (q == Qualifier::InOut) in_args[i] = load(lvs[i]);
  }
  return call_pure_or_inline(*sig, in_args, out_args, call.loc);
}

std::vector<NodeId> Lowerer::global_slots() const {
  std::vector<NodeId> slots;
  for (const Variable& v : vars_) {
    if (v.scope != 0) break;  // scope 0 holds the globals, declared before everything else
    if (v.kind != VarKind::Input)  // inputs are read-only; their nodes appear on first read
      slots.insert(slots.end(), v.slots.begin(), v.slots.end());
  }
  return slots;
}

RValue Lowerer::call_pure_or_inline(FunctionSig& sig, std::vector<RValue>& in_args, std::vector<LValue>& out_args,
                                    SourceLoc loc) {
  const FunctionDecl& fn = *sig.decl;
  bool candidate = !impure_functions_.count(sig.index) && !blackbox_names_.count(fn.name);
  for (const Param& p : fn.params) candidate &= p.qualifier == Qualifier::In;
  if (!candidate) return inline_call(sig, in_args, out_args, loc);
  const std::vector<NodeId> globals = global_slots();
  std::vector<NodeId> key = {NodeId(sig.index), mask_};
  for (const RValue& a : in_args) {
    key.insert(key.end(), a.s.begin(), a.s.end());
    key.push_back(kNoNode);  // separates the arguments
  }
  key.insert(key.end(), globals.begin(), globals.end());
  if (auto it = call_memo_.find(key); it != call_memo_.end()) {
    if (it->second.jumped) ++jumps_;
    return it->second.result;
  }
  const size_t blackboxes = program_.blackbox_calls.size();
  const long jumps = jumps_;
  RValue result = inline_call(sig, in_args, out_args, loc);
  if (global_slots() != globals || program_.blackbox_calls.size() != blackboxes)
    impure_functions_.insert(sig.index);
  else
    call_memo_.emplace(std::move(key), CallMemo{result, jumps_ != jumps});
  return result;
}

RValue Lowerer::inline_call(FunctionSig& sig, std::vector<RValue>& in_args, std::vector<LValue>& out_args,
                            SourceLoc loc) {
  const FunctionDecl& fn = *sig.decl;
  if (!fn.body) {
    diags_.error(loc, "function '" + signature_text(fn.name, sig.params) + "' is declared but never defined");
    return zero_value(sig.ret);
  }
  for (const Frame& f : frames_)
    if (f.fn == &fn) {
      diags_.error(loc, "recursive call to '" + fn.name + "': GLSL does not allow recursion");
      return zero_value(sig.ret);
    }
  if (frames_.size() >= size_t(kMaxInlineDepth))
    diags_.fatal(loc, std::string("function calls nested more than ") + std::to_string(kMaxInlineDepth) + " deep");
  if (++inlined_calls_ > kMaxInlinedCalls)
    diags_.fatal(loc, "more than " + std::to_string(kMaxInlinedCalls) +
                          " function calls inlined: the shader's calls multiply (each function calling the next "
                          "several times?)");
  used_[sig.index] = true;

  int32_t saved_bb = builder_.blackbox;
  int bb = -1;
  if (saved_bb < 0 && blackbox_names_.count(fn.name)) {
    bb = int(program_.blackbox_calls.size());
    program_.blackbox_calls.push_back(BlackBoxCall{fn.name, loc, {}});
    builder_.blackbox = bb;
  }
  NodeId call_mask = mask_;
  Frame frame;
  frame.fn = &fn;
  frame.scope_base = scopes_.size();
  frame.breakable_base = breakables_.size();
  frame.ret = sig.ret;
  frame.ret_slots = zero_value(sig.ret).s;
  frame.returned = cb(false);
  frames_.push_back(std::move(frame));
  push_scope();
  std::vector<int> param_vars(fn.params.size(), -1);
  for (size_t i = 0; i < fn.params.size(); ++i) {
    const Param& p = fn.params[i];
    Variable v;
    v.name = p.name;
    v.type = sig.params[i];
    v.read_only = p.is_const;
    v.escapes = p.qualifier != Qualifier::In;
    v.slots = p.qualifier == Qualifier::Out ? zero_value(v.type).s : in_args[i].s;
    param_vars[i] = declare(std::move(v), p.loc);
  }
  lower_block(fn.body->body, false);
  RValue result{sig.ret, frames_.back().ret_slots};
  std::vector<RValue> outs(fn.params.size());
  for (size_t i = 0; i < fn.params.size(); ++i)
    if (fn.params[i].qualifier != Qualifier::In && param_vars[i] >= 0)
      outs[i] = RValue{sig.params[i], vars_[size_t(param_vars[i])].slots};
  pop_scope();
  frames_.pop_back();
  set_mask(call_mask);
  if (bb >= 0) {
    program_.blackbox_calls[size_t(bb)].returns = result.s;
    builder_.blackbox = saved_bb;
  }
  for (size_t i = 0; i < fn.params.size(); ++i)
    if (fn.params[i].qualifier != Qualifier::In && outs[i].ok()) store(out_args[i], outs[i], loc);
  return result;
}

// ---- entry -------------------------------------------------------------------------

void Lowerer::lower_shader() {
  lower_globals();
  const FunctionSig* entry = nullptr;
  auto it = functions_.find("mainImage");
  if (it != functions_.end())
    for (const FunctionSig& s : it->second)
      if (s.params.size() == 2 && s.params[0] == TypeDesc::vec(Base::Float, 4) &&
          s.params[1] == TypeDesc::vec(Base::Float, 2) && s.decl->params[0].qualifier == Qualifier::Out &&
          s.decl->params[1].qualifier == Qualifier::In && s.ret.base == Base::Void && s.decl->body)
        entry = &s;
  if (!entry) {
    SourceLoc loc = it != functions_.end() ? it->second[0].decl->loc : SourceLoc{0, 0, 0};
    diags_.error(loc, "no entry point: expected 'void mainImage(out vec4 fragColor, in vec2 fragCoord)'");
  } else {
    FunctionSig sig = *entry;
    Variable coord;
    coord.name = "fragCoord";
    coord.input_name = "fragCoord";
    coord.type = TypeDesc::vec(Base::Float, 2);
    coord.kind = VarKind::Input;
    coord.input_kind = InputKind::FragCoord;
    coord.slots.assign(2, kNoNode);
    push_scope();
    int coord_var = declare(std::move(coord), {});
    std::vector<RValue> in_args(2);
    at(entry->decl->params[1].loc);  // fragCoord's nodes point at mainImage's parameter
    in_args[1] = read_var(coord_var);
    Variable color;
    color.name = "fragColor";
    color.type = TypeDesc::vec(Base::Float, 4);
    color.slots = zero_value(color.type).s;
    int color_var = declare(std::move(color), {});
    std::vector<LValue> out_args(2);
    out_args[0] = LValue{color_var, TypeDesc::vec(Base::Float, 4), {LValue::Alt{kNoNode, {0, 1, 2, 3}}}};
    inline_call(sig, in_args, out_args, entry->decl->loc);
    Output o;
    o.name = "fragColor";
    o.components = vars_[size_t(color_var)].slots;
    o.loc = entry->decl->loc;
    program_.outputs.push_back(std::move(o));
    for (int v : output_vars_) {
      Output out;
      out.name = vars_[size_t(v)].name;
      out.components = vars_[size_t(v)].slots;
      out.loc = vars_[size_t(v)].loc;
      program_.outputs.push_back(std::move(out));
    }
    pop_scope();
  }
  program_.builder_merged = builder_.merged_count();  // reported by the duplicates pass
}

void Lowerer::check_function(const FunctionDecl& fn) {
  check_only_ = true;
  lower_globals();
  auto it = functions_.find(fn.name);
  if (it == functions_.end()) return;
  for (FunctionSig& sig : it->second) {
    if (sig.decl != &fn || !sig.ok) continue;
    // Placeholder inputs stand for the arguments: a function is checked as if called
    // with unknown values.
    std::vector<RValue> in_args(sig.params.size());
    std::vector<LValue> out_args(sig.params.size());
    push_scope();
    for (size_t i = 0; i < sig.params.size(); ++i) {
      Variable v;
      v.name = std::string("__arg") + std::to_string(i);
      v.input_name = v.name;
      v.type = sig.params[i];
      v.kind = sig.params[i].base == Base::Sampler ? VarKind::Const : VarKind::Input;
      v.slots.assign(size_t(types_.slot_count(v.type)), kNoNode);
      if (v.kind == VarKind::Const) v.slots = {ci(0)};
      int id = declare(std::move(v), {});
      in_args[i] = read_var(id);
      Variable out;
      out.name = std::string("__out") + std::to_string(i);
      out.type = sig.params[i];
      out.slots = in_args[i].s;
      int oid = declare(std::move(out), {});
      std::vector<int> all(size_t(types_.slot_count(sig.params[i])));
      for (size_t k = 0; k < all.size(); ++k) all[k] = int(k);
      out_args[i] = LValue{oid, sig.params[i], {LValue::Alt{kNoNode, all}}};
    }
    inline_call(sig, in_args, out_args, fn.loc);
    pop_scope();
  }
}

}  // namespace st
