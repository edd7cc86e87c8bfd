// Expressions: operators with GLSL ES 3.00 typing (no implicit conversions), constructors,
// swizzles and fields, indexing (dynamic indices become select chains), assignments.
#include <algorithm>
#include <cstring>

#include "compiler/lowering.h"
#include "compiler/parser.h"

namespace st {

namespace {

Op arith_op(Operator op) {
  switch (op) {
    case Operator::Add: return Op::Add;
    case Operator::Sub: return Op::Sub;
    case Operator::Mul: return Op::Mul;
    case Operator::Div: return Op::Div;
    case Operator::Mod: return Op::Mod;
    case Operator::BitAnd: return Op::BitAnd;
    case Operator::BitOr: return Op::BitOr;
    case Operator::BitXor: return Op::BitXor;
    case Operator::Shl: return Op::Shl;
    case Operator::Shr: return Op::Shr;
    case Operator::Lt: return Op::Lt;
    case Operator::Le: return Op::Le;
    case Operator::Gt: return Op::Gt;
    default: return Op::Ge;
  }
}

std::string spelled(Operator op) { return std::string(operator_spelling(op)); }

}  // namespace

RValue Lowerer::lower(const Expr& e) {
  at(e.loc);
  return lower_expr(e);
}

RValue Lowerer::lower_expr(const Expr& e) {
  switch (e.kind) {
    case ExprKind::IntLit:
      return RValue{TypeDesc::scalar(Base::Int), {ci(int32_t(e.int_value))}};
    case ExprKind::UintLit: return RValue{TypeDesc::scalar(Base::Uint), {cu(e.int_value)}};
    case ExprKind::FloatLit: return RValue{TypeDesc::scalar(Base::Float), {cf(e.float_value)}};
    case ExprKind::BoolLit: return RValue{TypeDesc::scalar(Base::Bool), {cb(e.int_value != 0)}};
    case ExprKind::Ident: {
      int v = lookup(e.name);
      if (v < 0) {
        if (functions_.count(e.name) || is_builtin_function(e.name)) {
          diags_.error(e.loc, "'" + e.name + "' is a function; call it with '(...)'");
          return error_value();
        }
        if (e.name == "gl_FragCoord" || e.name == "gl_FragColor") {
          diags_.error(e.loc, "'" + e.name + "' is not available: use mainImage's " +
                                  (e.name == "gl_FragCoord" ? "fragCoord" : "fragColor") + " parameter");
          return error_value();
        }
        if (e.name == "iDate" || e.name == "iSampleRate" || e.name == "iChannelTime" || e.name == "iFrameRate") {
          diags_.error(e.loc, "uniform '" + e.name + "' is not provided by the renderer");
          return error_value();
        }
        std::string hint = closest_name(e.name, visible_names());
        diags_.error(e.loc, "undeclared identifier '" + e.name + "'" +
                                (hint.empty() ? std::string() : "; did you mean '" + hint + "'?"));
        return error_value();
      }
      return read_var(v);
    }
    case ExprKind::Unary:
      if (e.op == Operator::Inc || e.op == Operator::Dec) return lower_incdec(e, true);
      return lower_unary(e);
    case ExprKind::Postfix: return lower_incdec(e, false);
    case ExprKind::Binary:
      if (e.op == Operator::LogicalAnd || e.op == Operator::LogicalOr || e.op == Operator::LogicalXor)
        return lower_logical(e);
      return lower_binary(e);
    case ExprKind::Assign: return lower_assign(e);
    case ExprKind::Ternary: return lower_ternary(e);
    case ExprKind::Comma:
      lower(*e.kids[0]);
      return lower(*e.kids[1]);
    case ExprKind::Call: return lower_call(e);
    case ExprKind::Construct: return lower_construct(e);
    case ExprKind::Member: {
      RValue base = lower(*e.kids[0]);
      if (!base.ok()) return base;
      at(e.loc);
      return member(base, e.name, e.loc);
    }
    case ExprKind::Index: {
      RValue base = lower(*e.kids[0]);
      RValue index = lower(*e.kids[1]);
      if (!base.ok() || !index.ok()) return error_value();
      at(e.loc);
      return index_value(base, index, *e.kids[1], e.loc);
    }
    case ExprKind::Length: {
      RValue base = lower(*e.kids[0]);
      if (!base.ok()) return base;
      at(e.loc);
      if (base.type.is_array()) return RValue{TypeDesc::scalar(Base::Int), {ci(base.type.array)}};
      if (base.type.is_matrix()) return RValue{TypeDesc::scalar(Base::Int), {ci(base.type.cols)}};
      if (base.type.is_vector()) return RValue{TypeDesc::scalar(Base::Int), {ci(base.type.rows)}};
      diags_.error(e.loc, "'length()' needs an array, vector or matrix, found '" + tname(base.type) + "'");
      return error_value();
    }
  }
  return error_value();
}

// ---- operators ---------------------------------------------------------------------

RValue Lowerer::lower_binary(const Expr& e) {
  RValue a = lower(*e.kids[0]);
  RValue b = lower(*e.kids[1]);
  if (!a.ok() || !b.ok()) return error_value();
  at(e.loc);
  return arith(e.op, a, b, e.loc);
}

RValue Lowerer::compare_equal(bool equal, const RValue& a, const RValue& b, SourceLoc loc) {
  if (!(a.type == b.type) || a.type.base == Base::Void || types_.contains_sampler(a.type)) {
    diags_.error(loc, std::string("cannot compare '") + tname(a.type) + "' and '" + tname(b.type) + "' with '" +
                          (equal ? "==" : "!=") + "'" +
                          (a.type.is_numeric_base() && b.type.is_numeric_base() && a.type.base != b.type.base
                               ? " (GLSL ES 3.00 has no implicit conversions)"
                               : ""));
    return error_value();
  }
  NodeId r = cb(equal);
  for (size_t k = 0; k < a.s.size(); ++k) {
    NodeId c = mk(equal ? Op::Eq : Op::Ne, Type::Bool, {a.s[k], b.s[k]});
    r = equal ? and_(r, c) : or_(r, c);
  }
  return RValue{TypeDesc::scalar(Base::Bool), {r}};
}

RValue Lowerer::arith(Operator op, const RValue& a, const RValue& b, SourceLoc loc) {
  if (op == Operator::Eq || op == Operator::Ne) return compare_equal(op == Operator::Eq, a, b, loc);
  const TypeDesc& ta = a.type;
  const TypeDesc& tb = b.type;
  auto fail = [&]() {
    std::string hint;
    if (ta.is_numeric_base() && tb.is_numeric_base() && ta.base != tb.base)
      hint = " (GLSL ES 3.00 has no implicit conversions: use float(...), int(...) or a literal of the right type "
             "such as 1.0)";
    diags_.error(loc, "invalid operands to '" + spelled(op) + "': '" + tname(ta) + "' and '" + tname(tb) + "'" + hint);
    return error_value();
  };
  if (!ta.is_basic() || !tb.is_basic()) return fail();
  if (op == Operator::Lt || op == Operator::Gt || op == Operator::Le || op == Operator::Ge) {
    if (!ta.is_scalar() || !(ta == tb) || !ta.is_numeric_base()) return fail();
    return RValue{TypeDesc::scalar(Base::Bool), {mk(arith_op(op), Type::Bool, {a.s[0], b.s[0]})}};
  }
  bool shift = op == Operator::Shl || op == Operator::Shr;
  bool bitwise = op == Operator::BitAnd || op == Operator::BitOr || op == Operator::BitXor;
  if (shift) {
    if (!ta.is_integer() || !tb.is_integer() || ta.is_matrix() || tb.is_matrix()) return fail();
    if (ta.is_scalar() && !tb.is_scalar()) return fail();
    if (tb.is_vector() && tb.rows != ta.rows) return fail();
    Type t = ir_type(ta.base);
    RValue r{ta, {}};
    for (size_t k = 0; k < a.s.size(); ++k) {
      NodeId count = b.s[tb.is_scalar() ? 0 : k];
      if (tb.base != ta.base) count = mk(Op::Convert, t, {count});
      r.s.push_back(mk(arith_op(op), t, {a.s[k], count}));
    }
    return r;
  }
  if (ta.base != tb.base || !ta.is_numeric_base()) return fail();
  if ((bitwise || op == Operator::Mod) && !ta.is_integer()) return fail();
  Type t = ir_type(ta.base);
  // Linear-algebra products.
  if (op == Operator::Mul && (ta.is_matrix() || tb.is_matrix()) && !ta.is_scalar() && !tb.is_scalar()) {
    if (ta.is_matrix() && tb.is_matrix() && ta.cols != tb.rows) return fail();
    if (ta.is_matrix() && tb.is_vector() && ta.cols != tb.rows) return fail();
    if (ta.is_vector() && tb.is_matrix() && ta.rows != tb.rows) return fail();
    return mat_mul(a, b);
  }
  // Component-wise, with a scalar operand broadcast.
  TypeDesc rt;
  if (ta.is_scalar()) rt = tb;
  else if (tb.is_scalar()) rt = ta;
  else if (ta == tb) rt = ta;
  else return fail();
  RValue r{rt, {}};
  size_t n = std::max(a.s.size(), b.s.size());
  for (size_t k = 0; k < n; ++k) {
    NodeId x = a.s[ta.is_scalar() ? 0 : k];
    NodeId y = b.s[tb.is_scalar() ? 0 : k];
    r.s.push_back(mk(arith_op(op), t, {x, y}));
  }
  return r;
}

RValue Lowerer::mat_mul(const RValue& a, const RValue& b) {
  const TypeDesc& ta = a.type;
  const TypeDesc& tb = b.type;
  auto A = [&](int c, int r) { return a.s[size_t(c * ta.rows + r)]; };
  auto B = [&](int c, int r) { return b.s[size_t(c * tb.rows + r)]; };
  auto sum = [&](const std::vector<NodeId>& terms) {
    NodeId acc = terms[0];
    for (size_t i = 1; i < terms.size(); ++i) acc = mk(Op::Add, Type::F32, {acc, terms[i]});
    return acc;
  };
  RValue r;
  if (ta.is_matrix() && tb.is_matrix()) {
    r.type = TypeDesc::mat(tb.cols, ta.rows);
    for (int c = 0; c < tb.cols; ++c)
      for (int row = 0; row < ta.rows; ++row) {
        std::vector<NodeId> terms;
        for (int k = 0; k < ta.cols; ++k) terms.push_back(mk(Op::Mul, Type::F32, {A(k, row), B(c, k)}));
        r.s.push_back(sum(terms));
      }
  } else if (ta.is_matrix()) {  // m * v: v as a column
    r.type = TypeDesc::vec(Base::Float, ta.rows);
    for (int row = 0; row < ta.rows; ++row) {
      std::vector<NodeId> terms;
      for (int k = 0; k < ta.cols; ++k) terms.push_back(mk(Op::Mul, Type::F32, {A(k, row), b.s[size_t(k)]}));
      r.s.push_back(sum(terms));
    }
  } else {  // v * m: v as a row
    r.type = TypeDesc::vec(Base::Float, tb.cols);
    for (int c = 0; c < tb.cols; ++c) {
      if (options_.fp_mode == FpMode::Mesa) {
        // Mesa makes each component a dot product of v and a column (docs/MESA_FP.md §2).
        std::vector<NodeId> column;
        for (int k = 0; k < tb.rows; ++k) column.push_back(B(c, k));
        r.s.push_back(dot_nodes(a.s, column));
        continue;
      }
      std::vector<NodeId> terms;
      for (int k = 0; k < tb.rows; ++k) terms.push_back(mk(Op::Mul, Type::F32, {a.s[size_t(k)], B(c, k)}));
      r.s.push_back(sum(terms));
    }
  }
  return r;
}

RValue Lowerer::lower_unary(const Expr& e) {
  RValue a = lower(*e.kids[0]);
  if (!a.ok()) return a;
  at(e.loc);
  const TypeDesc& t = a.type;
  auto fail = [&]() {
    diags_.error(e.loc, "invalid operand to unary '" + spelled(e.op) + "': '" + tname(t) + "'");
    return error_value();
  };
  if (e.op == Operator::Add) return t.is_basic() && t.is_numeric_base() ? a : fail();
  if (e.op == Operator::Sub) {
    if (!t.is_basic() || !t.is_numeric_base()) return fail();
    RValue r{t, {}};
    for (NodeId n : a.s) r.s.push_back(mk(Op::Neg, ir_type(t.base), {n}));
    return r;
  }
  if (e.op == Operator::Not) {
    if (!(t == TypeDesc::scalar(Base::Bool))) return fail();
    return RValue{t, {not_(a.s[0])}};
  }
  // Operator::BitNot
  if (!t.is_scalar_or_vector() || !t.is_integer()) return fail();
  RValue r{t, {}};
  for (NodeId n : a.s) r.s.push_back(mk(Op::BitNot, ir_type(t.base), {n}));
  return r;
}

RValue Lowerer::lower_incdec(const Expr& e, bool prefix) {
  LValue lv = lower_lvalue(*e.kids[0], true);
  if (!lv.ok()) return error_value();
  if (!lv.type.is_basic() || !lv.type.is_numeric_base()) {
    diags_.error(e.loc, "'" + spelled(e.op) + "' needs a numeric variable, found '" + tname(lv.type) + "'");
    return error_value();
  }
  RValue old = load(lv);
  at(e.loc);
  RValue one{TypeDesc::scalar(lv.type.base), {one_of(lv.type.base)}};
  RValue updated = arith(e.op == Operator::Inc ? Operator::Add : Operator::Sub, old, one, e.loc);
  store(lv, updated, e.loc);
  return prefix ? updated : old;
}

RValue Lowerer::lower_assign(const Expr& e) {
  LValue lv = lower_lvalue(*e.kids[0], true);
  RValue rhs = lower(*e.kids[1]);
  if (!lv.ok() || !rhs.ok()) return error_value();
  at(e.loc);
  if (e.op != Operator::Assign) {
    RValue cur = load(lv);
    rhs = arith(compound_operation(e.op), cur, rhs, e.loc);
    if (!rhs.ok()) return error_value();
  }
  if (!(rhs.type == lv.type)) {
    std::string hint;
    if (lv.type.base == Base::Float && rhs.type.base == Base::Int && lv.type.rows == rhs.type.rows)
      hint = " (GLSL ES 3.00 has no implicit int-to-float conversion)";
    diags_.error(e.loc, "cannot assign a value of type '" + tname(rhs.type) + "' to '" + tname(lv.type) + "'" + hint);
    return error_value();
  }
  if (types_.contains_sampler(lv.type)) {
    diags_.error(e.loc, "samplers cannot be assigned");
    return error_value();
  }
  store(lv, rhs, e.loc);
  return rhs;
}

RValue Lowerer::lower_ternary(const Expr& e) {
  NodeId c = cond_value(*e.kids[0], "condition of '?:'");
  NodeId entry = mask_;
  set_mask(and_(entry, c));
  RValue a = lower(*e.kids[1]);
  set_mask(and_(entry, not_(c)));
  RValue b = lower(*e.kids[2]);
  set_mask(entry);
  if (!a.ok() || !b.ok()) return error_value();
  at(e.loc);
  if (!(a.type == b.type)) {
    diags_.error(e.loc, "the two sides of '?:' have different types: '" + tname(a.type) + "' and '" + tname(b.type) + "'");
    return error_value();
  }
  RValue r{a.type, {}};
  for (size_t k = 0; k < a.s.size(); ++k) r.s.push_back(select_(c, a.s[k], b.s[k]));
  return r;
}

RValue Lowerer::lower_logical(const Expr& e) {
  NodeId a = cond_value(*e.kids[0], ("left operand of '" + spelled(e.op) + "'").c_str());
  NodeId entry = mask_;
  // Short-circuit: the right side only runs where it decides the result.
  if (e.op == Operator::LogicalAnd) set_mask(and_(entry, a));
  else if (e.op == Operator::LogicalOr) set_mask(and_(entry, not_(a)));
  NodeId b = cond_value(*e.kids[1], ("right operand of '" + spelled(e.op) + "'").c_str());
  set_mask(entry);
  at(e.loc);
  NodeId r = e.op == Operator::LogicalAnd ? and_(a, b)
             : e.op == Operator::LogicalOr ? or_(a, b)
                                           : mk(Op::Xor, Type::Bool, {a, b});
  return RValue{TypeDesc::scalar(Base::Bool), {r}};
}

// ---- constructors ------------------------------------------------------------------

NodeId Lowerer::convert_scalar(NodeId n, Base from, Base to) {
  if (from == to) return n;
  return mk(Op::Convert, ir_type(to), {n});
}

RValue Lowerer::convert_to(const RValue& v, Base to) {
  RValue r{v.type, {}};
  r.type.base = to;
  for (NodeId n : v.s) r.s.push_back(convert_scalar(n, v.type.base, to));
  return r;
}

RValue Lowerer::lower_construct(const Expr& e) {
  TypeDesc t = resolve_type(e.type, true);
  std::vector<RValue> args;
  bool ok = t.ok();
  for (const ExprPtr& k : e.kids) {
    args.push_back(lower(*k));
    ok &= args.back().ok();
  }
  if (!ok) return error_value();
  at(e.loc);
  return construct(t, args, e.loc);
}

RValue Lowerer::construct(const TypeDesc& t, std::vector<RValue>& args, SourceLoc loc) {
  auto fail = [&](const std::string& why) {
    diags_.error(loc, "cannot construct '" + tname(t.array == -1 ? t.element() : t) + "'" +
                          (t.array == -1 ? "[]" : "") + ": " + why);
    return error_value();
  };
  if (t.is_array() || t.array == -1) {
    TypeDesc elem = t.element();
    if (t.array > 0 && int(args.size()) != t.array)
      return fail("expected " + std::to_string(t.array) + std::string(" elements, found ") + std::to_string(args.size()));
    if (args.empty()) return fail("no elements");
    RValue r{elem, {}};
    r.type.array = int(args.size());
    for (size_t i = 0; i < args.size(); ++i) {
      if (!(args[i].type == elem))
        return fail("element " + std::to_string(i + 1) + " has type '" + tname(args[i].type) + "'");
      r.s.insert(r.s.end(), args[i].s.begin(), args[i].s.end());
    }
    return r;
  }
  if (t.base == Base::Struct) {
    const StructInfo& si = types_.struct_info(t.struct_id);
    if (args.size() != si.fields.size())
      return fail("expected " + std::to_string(si.fields.size()) + std::string(" arguments, found ") + std::to_string(args.size()));
    RValue r{t, {}};
    for (size_t i = 0; i < args.size(); ++i) {
      if (!(args[i].type == si.fields[i].second))
        return fail("field '" + si.fields[i].first + "' has type '" + tname(si.fields[i].second) + "', argument " +
                    std::to_string(i + 1) + " has type '" + tname(args[i].type) + "'");
      r.s.insert(r.s.end(), args[i].s.begin(), args[i].s.end());
    }
    return r;
  }
  if (!t.is_basic()) return fail("not a constructible type");
  if (args.empty()) return fail("no arguments");
  for (const RValue& a : args)
    if (!a.type.is_basic()) return fail("argument of type '" + tname(a.type) + "'");
  int n = t.rows * t.cols;
  RValue r{t, {}};
  // One scalar: broadcast (vectors) or diagonal (matrices).
  if (args.size() == 1 && args[0].type.is_scalar()) {
    NodeId x = convert_scalar(args[0].s[0], args[0].type.base, t.base);
    if (t.is_matrix()) {
      NodeId zero = cf(0.0f);
      for (int c = 0; c < t.cols; ++c)
        for (int row = 0; row < t.rows; ++row) r.s.push_back(c == row ? x : zero);
    } else {
      r.s.assign(size_t(n), x);
    }
    return r;
  }
  // Matrix from matrix: overlapping part copied, the rest from the identity.
  if (t.is_matrix() && args[0].type.is_matrix()) {
    if (args.size() != 1) return fail("a matrix argument must be the only one");
    const TypeDesc& s = args[0].type;
    for (int c = 0; c < t.cols; ++c)
      for (int row = 0; row < t.rows; ++row)
        r.s.push_back(c < s.cols && row < s.rows ? args[0].s[size_t(c * s.rows + row)] : cf(c == row ? 1.0f : 0.0f));
    return r;
  }
  int have = 0;
  for (size_t i = 0; i < args.size(); ++i) {
    if (t.is_matrix() && args[i].type.is_matrix()) return fail("a matrix argument must be the only one");
    if (have >= n) return fail("too many arguments");
    for (size_t k = 0; k < args[i].s.size() && have < n; ++k, ++have)
      r.s.push_back(convert_scalar(args[i].s[k], args[i].type.base, t.base));
  }
  if (have < n) {
    if (t.is_scalar()) return r;
    return fail("not enough components: " + std::to_string(have) + std::string(" of ") + std::to_string(n));
  }
  return r;
}

// ---- members and indexing ----------------------------------------------------------

bool Lowerer::swizzle_indices(const TypeDesc& t, const std::string& field, SourceLoc loc, std::vector<int>& idx) {
  static const char* kSets[] = {"xyzw", "rgba", "stpq"};
  if (field.size() > 4) {
    diags_.error(loc, "swizzle '" + field + "' has more than 4 components");
    return false;
  }
  int set = -1;
  for (char c : field) {
    int found = -1, which = -1;
    for (int s = 0; s < 3; ++s) {
      const char* p = std::strchr(kSets[s], c);
      if (p && c) {
        found = int(p - kSets[s]);
        which = s;
      }
    }
    if (found < 0 || (set >= 0 && which != set)) {
      diags_.error(loc, "invalid swizzle '" + field + "' on '" + tname(t) + "'");
      return false;
    }
    set = which;
    if (found >= t.rows) {
      diags_.error(loc, "swizzle '" + field + "' reads component '" + std::string(1, c) + "' of a " +
                            std::to_string(t.rows) + "-component vector");
      return false;
    }
    idx.push_back(found);
  }
  return !idx.empty();
}

RValue Lowerer::member(const RValue& base, const std::string& field, SourceLoc loc) {
  const TypeDesc& t = base.type;
  if (t.base == Base::Struct && !t.is_array()) {
    const StructInfo& si = types_.struct_info(t.struct_id);
    for (size_t f = 0; f < si.fields.size(); ++f)
      if (si.fields[f].first == field) return slice(base, si.offsets[f], si.fields[f].second);
    std::vector<std::string> names;
    for (const auto& fl : si.fields) names.push_back(fl.first);
    std::string hint = closest_name(field, names);
    diags_.error(loc, "struct '" + si.name + "' has no field '" + field + "'" +
                          (hint.empty() ? std::string() : "; did you mean '" + hint + "'?"));
    return error_value();
  }
  if (t.is_vector()) {
    std::vector<int> idx;
    if (!swizzle_indices(t, field, loc, idx)) return error_value();
    RValue r{TypeDesc::vec(t.base, int(idx.size())), {}};
    for (int i : idx) r.s.push_back(base.s[size_t(i)]);
    return r;
  }
  diags_.error(loc, "'" + tname(t) + "' has no member '" + field + "'");
  return error_value();
}

// Slots per element and element count of an indexable type.
int Lowerer::element_slots(const TypeDesc& t, TypeDesc& elem, int& count, SourceLoc loc) {
  if (t.is_array()) {
    elem = t.element();
    count = t.array;
  } else if (t.is_matrix()) {
    elem = t.column();
    count = t.cols;
  } else if (t.is_vector()) {
    elem = t.component();
    count = t.rows;
  } else {
    diags_.error(loc, "'" + tname(t) + "' cannot be indexed");
    return -1;
  }
  return types_.slot_count(elem);
}

RValue Lowerer::index_value(const RValue& base, const RValue& index, const Expr& index_expr, SourceLoc loc) {
  TypeDesc elem;
  int count = 0;
  int per = element_slots(base.type, elem, count, loc);
  if (per < 0) return error_value();
  if (!index.type.is_scalar() || !index.type.is_integer()) {
    diags_.error(index_expr.loc, "index must be an int or uint, found '" + tname(index.type) + "'");
    return error_value();
  }
  NodeId i = index.s[0];
  if (is_const(i)) {
    int64_t k = index.type.base == Base::Int ? int64_t(int32_t(g()[i].imm)) : int64_t(g()[i].imm);
    if (k < 0 || k >= count) {
      diags_.error(index_expr.loc, std::string("index ") + std::to_string(k) + " is out of range for '" + tname(base.type) + "'");
      return error_value();
    }
    return slice(base, int(k) * per, elem);
  }
  // Dynamic index: a select chain (out-of-range reads give the last element).
  RValue r = slice(base, (count - 1) * per, elem);
  Type it = ir_type(index.type.base);
  for (int k = count - 1; k-- > 0;) {
    NodeId kc = it == Type::I32 ? ci(k) : cu(uint32_t(k));
    NodeId eq = mk(Op::Eq, Type::Bool, {i, kc});
    for (int s = 0; s < per; ++s) r.s[size_t(s)] = select_(eq, base.s[size_t(k * per + s)], r.s[size_t(s)]);
  }
  return r;
}

bool Lowerer::is_lvalue_expr(const Expr& e) const {
  if (e.kind == ExprKind::Ident) return true;
  if (e.kind == ExprKind::Member || e.kind == ExprKind::Index) return is_lvalue_expr(*e.kids[0]);
  return false;
}

LValue Lowerer::lower_lvalue(const Expr& e, bool for_write) {
  at(e.loc);
  if (e.kind == ExprKind::Ident) {
    int v = lookup(e.name);
    if (v < 0) {
      std::string hint = closest_name(e.name, visible_names());
      diags_.error(e.loc, "undeclared identifier '" + e.name + "'" +
                              (hint.empty() ? std::string() : "; did you mean '" + hint + "'?"));
      return {};
    }
    const Variable& var = vars_[size_t(v)];
    if (!var.type.ok()) return {};  // its declaration already failed
    if (for_write && var.read_only) {
      const char* what = var.kind == VarKind::Input ? "an input" : "read-only";
      diags_.error(e.loc, "cannot assign to '" + var.name + "': it is " + what);
      return {};
    }
    LValue lv;
    lv.var = v;
    lv.type = var.type;
    LValue::Alt alt;
    for (int i = 0; i < types_.slot_count(var.type); ++i) alt.slots.push_back(i);
    lv.alts.push_back(std::move(alt));
    return lv;
  }
  if (e.kind == ExprKind::Member) {
    LValue base = lower_lvalue(*e.kids[0], for_write);
    if (!base.ok()) return {};
    at(e.loc);
    const TypeDesc& t = base.type;
    std::vector<int> pick;
    TypeDesc rt;
    if (t.base == Base::Struct && !t.is_array()) {
      const StructInfo& si = types_.struct_info(t.struct_id);
      int f = -1;
      for (size_t i = 0; i < si.fields.size(); ++i)
        if (si.fields[i].first == e.name) f = int(i);
      if (f < 0) {
        std::vector<std::string> names;
        for (const auto& fl : si.fields) names.push_back(fl.first);
        std::string hint = closest_name(e.name, names);
        diags_.error(e.loc, "struct '" + si.name + "' has no field '" + e.name + "'" +
                                (hint.empty() ? std::string() : "; did you mean '" + hint + "'?"));
        return {};
      }
      rt = si.fields[size_t(f)].second;
      for (int k = 0; k < types_.slot_count(rt); ++k) pick.push_back(si.offsets[size_t(f)] + k);
    } else if (t.is_vector()) {
      if (!swizzle_indices(t, e.name, e.loc, pick)) return {};
      if (for_write)
        for (size_t a = 0; a < pick.size(); ++a)
          for (size_t b = a + 1; b < pick.size(); ++b)
            if (pick[a] == pick[b]) {
              diags_.error(e.loc, "swizzle '" + e.name + "' repeats a component and cannot be assigned to");
              return {};
            }
      rt = TypeDesc::vec(t.base, int(pick.size()));
    } else {
      diags_.error(e.loc, "'" + tname(t) + "' has no member '" + e.name + "'");
      return {};
    }
    LValue lv;
    lv.var = base.var;
    lv.type = rt;
    for (const LValue::Alt& alt : base.alts) {
      LValue::Alt na{alt.cond, {}};
      for (int p : pick) na.slots.push_back(alt.slots[size_t(p)]);
      lv.alts.push_back(std::move(na));
    }
    return lv;
  }
  if (e.kind == ExprKind::Index) {
    LValue base = lower_lvalue(*e.kids[0], for_write);
    RValue index = lower(*e.kids[1]);
    if (!base.ok() || !index.ok()) return {};
    at(e.loc);
    TypeDesc elem;
    int count = 0;
    int per = element_slots(base.type, elem, count, e.loc);
    if (per < 0) return {};
    if (!index.type.is_scalar() || !index.type.is_integer()) {
      diags_.error(e.kids[1]->loc, "index must be an int or uint, found '" + tname(index.type) + "'");
      return {};
    }
    NodeId i = index.s[0];
    LValue lv;
    lv.var = base.var;
    lv.type = elem;
    if (is_const(i)) {
      int64_t k = index.type.base == Base::Int ? int64_t(int32_t(g()[i].imm)) : int64_t(g()[i].imm);
      if (k < 0 || k >= count) {
        diags_.error(e.kids[1]->loc, std::string("index ") + std::to_string(k) + " is out of range for '" + tname(base.type) + "'");
        return {};
      }
      for (const LValue::Alt& alt : base.alts) {
        LValue::Alt na{alt.cond, {}};
        for (int s = 0; s < per; ++s) na.slots.push_back(alt.slots[size_t(k * per + s)]);
        lv.alts.push_back(std::move(na));
      }
      return lv;
    }
    Type it = ir_type(index.type.base);
    for (const LValue::Alt& alt : base.alts)
      for (int k = 0; k < count; ++k) {
        NodeId eq = mk(Op::Eq, Type::Bool, {i, it == Type::I32 ? ci(k) : cu(uint32_t(k))});
        LValue::Alt na{alt.cond == kNoNode ? eq : and_(alt.cond, eq), {}};
        for (int s = 0; s < per; ++s) na.slots.push_back(alt.slots[size_t(k * per + s)]);
        lv.alts.push_back(std::move(na));
      }
    if (lv.alts.size() > 4096) {
      diags_.error(e.loc, "too many dynamically indexed targets in one assignment");
      return {};
    }
    return lv;
  }
  diags_.error(e.loc, "expression is not assignable");
  return {};
}

// ---- calls -------------------------------------------------------------------------

RValue Lowerer::lower_call(const Expr& e) {
  auto it = functions_.find(e.name);
  if (it != functions_.end()) {
    std::vector<FunctionSig*> candidates;
    for (FunctionSig& s : it->second) candidates.push_back(&s);
    return call_user(e, candidates);
  }
  if (!is_builtin_function(e.name)) {
    std::vector<std::string> names;
    for (const auto& [n, list] : functions_) names.push_back(n);
    static const char* kBuiltins[] = {
        "radians", "degrees", "sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "asinh",
        "acosh", "atanh", "pow", "exp", "log", "exp2", "log2", "sqrt", "inversesqrt", "abs", "sign", "floor",
        "ceil", "trunc", "round", "roundEven", "fract", "mod", "min", "max", "clamp", "mix", "step",
        "smoothstep", "isnan", "isinf", "floatBitsToInt", "floatBitsToUint", "intBitsToFloat",
        "uintBitsToFloat", "length", "distance", "dot", "cross", "normalize", "faceforward", "reflect",
        "refract", "matrixCompMult", "outerProduct", "transpose", "determinant", "inverse", "lessThan",
        "lessThanEqual", "greaterThan", "greaterThanEqual", "equal", "notEqual", "any", "all", "not",
        "texture", "textureLod", "dFdx", "dFdy", "fwidth", "modf"};
    for (const char* b : kBuiltins) names.push_back(b);
    std::string hint = closest_name(e.name, names);
    if (lookup(e.name) >= 0) {
      diags_.error(e.loc, "'" + e.name + "' is a variable, not a function");
      return error_value();
    }
    diags_.error(e.loc, "unknown function '" + e.name + "'" +
                            (hint.empty() ? std::string() : "; did you mean '" + hint + "'?"));
    for (const ExprPtr& k : e.kids) lower(*k);  // still report errors in the arguments
    return error_value();
  }
  if (e.name == "modf") return lower_modf(e);
  std::vector<RValue> args;
  bool ok = true;
  for (const ExprPtr& k : e.kids) {
    args.push_back(lower(*k));
    ok &= args.back().ok();
  }
  if (!ok) return error_value();
  at(e.loc);
  std::optional<RValue> r = builtin_call(e.name, args, e.loc);
  return r ? *r : error_value();
}

// modf(x, out i): the one built-in with an out parameter. i = trunc(x), and the result is
// x - trunc(x): both keep x's sign, as GLSL ES 3.00 §8.3 asks.
RValue Lowerer::lower_modf(const Expr& e) {
  if (e.kids.size() != 2) {
    diags_.error(e.loc, "modf takes two arguments (x, out i), found " + std::to_string(e.kids.size()));
    return error_value();
  }
  RValue x = lower(*e.kids[0]);
  LValue whole = lower_lvalue(*e.kids[1], true);
  if (!x.ok() || !whole.ok()) return error_value();
  if (!x.type.is_scalar_or_vector() || x.type.base != Base::Float || !(whole.type == x.type)) {
    diags_.error(e.loc, "modf needs (genType x, out genType i) of one float type, found '" + tname(x.type) + "' and '" +
                            tname(whole.type) + "'");
    return error_value();
  }
  at(e.loc);
  RValue integer{x.type, {}}, fraction{x.type, {}};
  for (NodeId v : x.s) {
    integer.s.push_back(mk(Op::Trunc, Type::F32, {v}));
    fraction.s.push_back(mk(Op::Sub, Type::F32, {v, integer.s.back()}));
  }
  store(whole, integer, e.loc);
  return fraction;
}

}  // namespace st
