// GLSL ES 3.00 built-in functions, decomposed into scalar ops. Multi-node helpers
// (length, dot, normalize, mix, smoothstep, clamp, matrix functions, texture, ...) record
// a BlackBoxCall so the trace passes can treat their insides as one value.
#include <algorithm>
#include <bit>
#include <cmath>
#include <unordered_map>
#include <unordered_set>

#include "compiler/lowering.h"

namespace st {

namespace {

const std::unordered_map<std::string, Op>& unary_float_ops() {
  static const std::unordered_map<std::string, Op> m = {
      {"sin", Op::Sin},     {"cos", Op::Cos},       {"tan", Op::Tan},     {"asin", Op::Asin},
      {"acos", Op::Acos},   {"sinh", Op::Sinh},     {"cosh", Op::Cosh},   {"tanh", Op::Tanh},
      {"asinh", Op::Asinh}, {"acosh", Op::Acosh},   {"atanh", Op::Atanh}, {"exp", Op::Exp},
      {"log", Op::Log},     {"exp2", Op::Exp2},     {"log2", Op::Log2},   {"sqrt", Op::Sqrt},
      {"inversesqrt", Op::InverseSqrt}, {"floor", Op::Floor}, {"ceil", Op::Ceil}, {"trunc", Op::Trunc},
      {"round", Op::Round}, {"roundEven", Op::RoundEven}, {"fract", Op::Fract}};
  return m;
}

// Built-ins lowered outside the table: the derivatives (lower_derivatives.cpp) and modf
// (its out parameter, lower_modf).
const std::unordered_set<std::string>& builtins_lowered_elsewhere() {
  static const std::unordered_set<std::string> s = {"dFdx", "dFdy", "fwidth", "modf"};
  return s;
}

// Each refusal says why: not in the language Shadertoy compiles (WebGL 2's GLSL ES 3.00),
// or in it but not implemented here.
const std::unordered_map<std::string, std::string>& unsupported_builtins() {
  static const std::unordered_map<std::string, std::string> kUnsupported = {
      {"fma", "is not in GLSL ES 3.00 (Shadertoy's WebGL 2 language; ES 3.20 added it)"},
      {"frexp", "is not in GLSL ES 3.00 (Shadertoy's WebGL 2 language; ES 3.10 added it)"},
      {"ldexp", "is not in GLSL ES 3.00 (Shadertoy's WebGL 2 language; ES 3.10 added it)"},
      {"texture2D", "is GLSL ES 1.00's name; in GLSL ES 3.00 it is texture(sampler, uv)"},
      {"textureGrad", "is not supported (the texture functions: texture, textureLod, textureProj, "
                      "textureOffset, texelFetch, textureSize)"},
      {"packUnorm2x16", "is not supported (no packing built-ins)"},
      {"unpackUnorm2x16", "is not supported (no packing built-ins)"},
      {"packSnorm2x16", "is not supported (no packing built-ins)"},
      {"unpackSnorm2x16", "is not supported (no packing built-ins)"},
      {"packHalf2x16", "is not supported (no packing built-ins)"},
      {"unpackHalf2x16", "is not supported (no packing built-ins)"}};
  return kUnsupported;
}

}  // namespace

bool Lowerer::is_builtin_function(const std::string& name) const {
  return builtin_table().count(name) || builtins_lowered_elsewhere().count(name) || unsupported_builtins().count(name);
}

RValue Lowerer::builtin_error(const std::string& name, const std::vector<RValue>& args, SourceLoc loc) {
  std::vector<TypeDesc> types;
  for (const RValue& a : args) types.push_back(a.type);
  diags_.error(loc, "no matching overload of built-in '" + signature_text(name, types) + "'");
  return error_value();
}

NodeId Lowerer::dot_nodes(const std::vector<NodeId>& a, const std::vector<NodeId>& b) {
  if (options_.fp_mode == FpMode::Mesa) {
    // Mesa lowers a dot product for llvmpipe as x0 + (x1 + (x2 + x3)) (docs/MESA_FP.md §2).
    NodeId acc = mk(Op::Mul, Type::F32, {a.back(), b.back()});
    for (size_t i = a.size() - 1; i-- > 0;) acc = mk(Op::Add, Type::F32, {mk(Op::Mul, Type::F32, {a[i], b[i]}), acc});
    return acc;
  }
  NodeId acc = mk(Op::Mul, Type::F32, {a[0], b[0]});
  for (size_t i = 1; i < a.size(); ++i) acc = mk(Op::Add, Type::F32, {acc, mk(Op::Mul, Type::F32, {a[i], b[i]})});
  return acc;
}

// Column-major n x n matrix; Laplace expansion along the first column.
NodeId Lowerer::determinant_nodes(const std::vector<NodeId>& m, int n) {
  if (n == 1) return m[0];
  if (n == 2) return mk(Op::Sub, Type::F32, {mk(Op::Mul, Type::F32, {m[0], m[3]}), mk(Op::Mul, Type::F32, {m[2], m[1]})});
  NodeId acc = kNoNode;
  for (int r = 0; r < n; ++r) {
    std::vector<NodeId> minor;
    for (int c = 1; c < n; ++c)
      for (int rr = 0; rr < n; ++rr)
        if (rr != r) minor.push_back(m[size_t(c * n + rr)]);
    NodeId term = mk(Op::Mul, Type::F32, {m[size_t(r)], determinant_nodes(minor, n - 1)});
    if (acc == kNoNode) acc = term;
    else acc = mk(r % 2 ? Op::Sub : Op::Add, Type::F32, {acc, term});
  }
  return acc;
}

// texture(s, uv [, bias]), textureLod(s, uv, lod), textureProj(s, vec3 | vec4 [, bias]) and
// textureOffset(s, uv, ivec2 [, bias]): one bilinear lookup at a level (texture reads level 0,
// plus its bias; compiler/LANGUAGE.md).
RValue Lowerer::texture_call(const std::string& name, std::vector<RValue>& args, SourceLoc loc) {
  const TypeDesc f1 = TypeDesc::scalar(Base::Float), v2 = TypeDesc::vec(Base::Float, 2);
  auto is = [&](size_t i, const TypeDesc& t) { return i < args.size() && args[i].type == t; };
  bool ok = !args.empty() && args[0].type.base == Base::Sampler && !args[0].type.is_array();
  size_t fixed = 2;  // the arguments before an optional bias
  if (name == "textureLod") {
    ok = ok && is(1, v2) && is(2, f1);
    fixed = 3;
  } else if (name == "textureOffset") {
    ok = ok && is(1, v2) && is(2, TypeDesc::vec(Base::Int, 2));
    fixed = 3;
  } else if (name == "textureProj") {
    ok = ok && (is(1, TypeDesc::vec(Base::Float, 3)) || is(1, TypeDesc::vec(Base::Float, 4)));
  } else {
    ok = ok && is(1, v2);
  }
  const bool bias = name != "textureLod" && args.size() == fixed + 1 && is(fixed, f1);
  if (!ok || (args.size() != fixed && !bias)) return builtin_error(name, args, loc);
  const int channel = sampler_channel(args[0], loc);
  if (channel < 0) return error_value();
  NodeId u = args[1].s[0], v = args[1].s[1];
  if (name == "textureProj") {
    const NodeId q = args[1].s.back();  // p.z of a vec3, p.w of a vec4
    u = mk(Op::Div, Type::F32, {u, q});
    v = mk(Op::Div, Type::F32, {v, q});
  } else if (name == "textureOffset") {  // the offset is in texels of level 0
    for (int c = 0; c < 2; ++c) {
      const NodeId size = channel_resolution(channel, c, loc);
      if (size == kNoNode) return error_value();
      NodeId& coord = c == 0 ? u : v;
      coord = mk(Op::Add, Type::F32, {coord, mk(Op::Div, Type::F32, {mk(Op::Convert, Type::F32, {args[2].s[size_t(c)]}), size})});
    }
  }
  const NodeId level = name == "textureLod" ? args[2].s[0] : bias ? args[fixed].s[0] : cf(0.0f);
  RValue r{TypeDesc::vec(Base::Float, 4), {}};
  for (int c = 0; c < 4; ++c) r.s.push_back(mk(Op::Texture, Type::F32, {u, v, level}, uint32_t(channel * 4 + c)));
  return r;
}

// Component `component` (0: width, 1: height) of iChannelResolution[channel], a float;
// kNoNode after an error.
NodeId Lowerer::channel_resolution(int channel, int component, SourceLoc loc) {
  const int var = lookup("iChannelResolution");
  if (var < 0 || vars_[size_t(var)].kind != VarKind::Input) {
    diags_.error(loc, "this texture function needs the built-in iChannelResolution, which a declaration here hides");
    return kNoNode;
  }
  return input_node(vars_[size_t(var)], channel * 3 + component);
}

// The sampler argument's channel (a constant: iChannel0-3, also through `in` parameters),
// recorded in Program::textures_used; -1 after an error.
int Lowerer::sampler_channel(const RValue& sampler, SourceLoc loc) {
  NodeId ch = sampler.s[0];
  if (!is_const(ch)) {
    diags_.error(loc, "the sampler must be one of iChannel0-3");
    return -1;
  }
  const int channel = int(g()[ch].imm);
  if (std::find(program_.textures_used.begin(), program_.textures_used.end(), channel) == program_.textures_used.end())
    program_.textures_used.push_back(channel);
  return channel;
}

// texelFetch(sampler, ivec2 texel, int level): Op::Texture in its fetch form (ir.h).
RValue Lowerer::texel_fetch(std::vector<RValue>& args, SourceLoc loc) {
  if (args.size() != 3 || args[0].type.base != Base::Sampler || args[0].type.is_array() ||
      !(args[1].type == TypeDesc::vec(Base::Int, 2)) || !(args[2].type == TypeDesc::scalar(Base::Int)))
    return builtin_error("texelFetch", args, loc);
  const int channel = sampler_channel(args[0], loc);
  if (channel < 0) return error_value();
  const NodeId x = mk(Op::Convert, Type::F32, {args[1].s[0]}), y = mk(Op::Convert, Type::F32, {args[1].s[1]});
  const NodeId level = mk(Op::Convert, Type::F32, {args[2].s[0]});
  RValue r{TypeDesc::vec(Base::Float, 4), {}};
  for (int c = 0; c < 4; ++c)
    r.s.push_back(mk(Op::Texture, Type::F32, {x, y, level}, uint32_t(channel * 4 + c) + kTexelFetch));
  return r;
}

// textureSize(sampler, int level): the size the renderer gives iChannelResolution[N] (the
// bound image's; 0 when none is), halved `level` times and at least 1, as GL's levels are.
RValue Lowerer::texture_size(std::vector<RValue>& args, SourceLoc loc) {
  if (args.size() != 2 || args[0].type.base != Base::Sampler || args[0].type.is_array() ||
      !(args[1].type == TypeDesc::scalar(Base::Int)))
    return builtin_error("textureSize", args, loc);
  const int channel = sampler_channel(args[0], loc);
  if (channel < 0) return error_value();
  RValue r{TypeDesc::vec(Base::Int, 2), {}};
  for (int c = 0; c < 2; ++c) {
    const NodeId resolution = channel_resolution(channel, c, loc);
    if (resolution == kNoNode) return error_value();
    const NodeId extent = mk(Op::Convert, Type::I32, {resolution});
    const NodeId halved = mk(Op::Max, Type::I32, {mk(Op::Shr, Type::I32, {extent, args[1].s[0]}), ci(1)});
    r.s.push_back(mk(Op::Min, Type::I32, {extent, halved}));  // an unbound channel stays 0
  }
  return r;
}

std::optional<RValue> Lowerer::builtin_call(const std::string& name, std::vector<RValue>& args, SourceLoc loc) {
  if (!is_builtin_function(name)) return std::nullopt;
  if (name == "dFdx" || name == "dFdy" || name == "fwidth") {
    if (args.size() != 1 || !args[0].type.is_scalar_or_vector() || args[0].type.base != Base::Float)
      return builtin_error(name, args, loc);
    return derivative(name, args[0], loc);
  }
  if (const auto it = unsupported_builtins().find(name); it != unsupported_builtins().end()) {
    diags_.error(loc, "built-in '" + name + "' " + it->second);
    return error_value();
  }
  const auto& table = builtin_table();
  const auto it = table.find(name);
  if (it == table.end()) return builtin_error(name, args, loc);  // modf takes its own path (lower_modf)
  BuiltinCall call{name, args, loc};
  return (this->*(it->second))(call);
}

// Every built-in function we lower, by name: one lowering per family sharing one rule.
const std::unordered_map<std::string, Lowerer::BuiltinLowering>& Lowerer::builtin_table() {
  static const std::unordered_map<std::string, BuiltinLowering> table = [] {
    std::unordered_map<std::string, BuiltinLowering> t = {
      {"radians", &Lowerer::lower_angle_units},
      {"degrees", &Lowerer::lower_angle_units},
      {"abs", &Lowerer::lower_abs_sign},
      {"sign", &Lowerer::lower_abs_sign},
      {"atan", &Lowerer::lower_atan},
      {"pow", &Lowerer::lower_pow},
      {"mod", &Lowerer::lower_mod_min_max},
      {"min", &Lowerer::lower_mod_min_max},
      {"max", &Lowerer::lower_mod_min_max},
      {"clamp", &Lowerer::lower_clamp},
      {"mix", &Lowerer::lower_mix},
      {"step", &Lowerer::lower_step},
      {"smoothstep", &Lowerer::lower_smoothstep},
      {"isnan", &Lowerer::lower_isnan_isinf},
      {"isinf", &Lowerer::lower_isnan_isinf},
      {"floatBitsToInt", &Lowerer::lower_bit_casts},
      {"floatBitsToUint", &Lowerer::lower_bit_casts},
      {"intBitsToFloat", &Lowerer::lower_bit_casts},
      {"uintBitsToFloat", &Lowerer::lower_bit_casts},
      {"length", &Lowerer::lower_geometric},
      {"distance", &Lowerer::lower_geometric},
      {"dot", &Lowerer::lower_geometric},
      {"normalize", &Lowerer::lower_geometric},
      {"cross", &Lowerer::lower_cross},
      {"faceforward", &Lowerer::lower_faceforward},
      {"reflect", &Lowerer::lower_reflect},
      {"refract", &Lowerer::lower_refract},
      {"matrixCompMult", &Lowerer::lower_matrix_comp_mult},
      {"outerProduct", &Lowerer::lower_outer_product},
      {"transpose", &Lowerer::lower_square_matrix_functions},
      {"determinant", &Lowerer::lower_square_matrix_functions},
      {"inverse", &Lowerer::lower_square_matrix_functions},
      {"lessThan", &Lowerer::lower_vector_comparisons},
      {"lessThanEqual", &Lowerer::lower_vector_comparisons},
      {"greaterThan", &Lowerer::lower_vector_comparisons},
      {"greaterThanEqual", &Lowerer::lower_vector_comparisons},
      {"equal", &Lowerer::lower_vector_comparisons},
      {"notEqual", &Lowerer::lower_vector_comparisons},
      {"any", &Lowerer::lower_bool_vector_functions},
      {"all", &Lowerer::lower_bool_vector_functions},
      {"not", &Lowerer::lower_bool_vector_functions},
      {"textureSize", &Lowerer::lower_texture_size_call},
      {"texture", &Lowerer::lower_texture_lookup},
      {"textureLod", &Lowerer::lower_texture_lookup},
      {"textureProj", &Lowerer::lower_texture_lookup},
      {"textureOffset", &Lowerer::lower_texture_lookup},
      {"texelFetch", &Lowerer::lower_texture_lookup},
    };
    for (const auto& [name, op] : unary_float_ops()) t.emplace(name, &Lowerer::lower_unary_float);
    return t;
  }();
  return table;
}

bool Lowerer::float_arg(const BuiltinCall& c, size_t i) const {
  return i < c.args.size() && c.args[i].type.is_scalar_or_vector() && c.args[i].type.base == Base::Float;
}

bool Lowerer::numeric_arg(const BuiltinCall& c, size_t i) const {
  return i < c.args.size() && c.args[i].type.is_scalar_or_vector() && c.args[i].type.is_numeric_base();
}

NodeId Lowerer::component(const BuiltinCall& c, size_t i, size_t k) const {
  return c.args[i].type.is_scalar() ? c.args[i].s[0] : c.args[i].s[k];
}

RValue Lowerer::no_overload(const BuiltinCall& c) { return builtin_error(c.name, c.args, c.loc); }

RValue Lowerer::pairwise(const BuiltinCall& c, Op op, Type type, TypeDesc result) {
  RValue r{result, {}};
  for (size_t k = 0; k < c.args[0].s.size(); ++k) r.s.push_back(mk(op, type, {c.args[0].s[k], c.args[1].s[k]}));
  return r;
}

// Black-box bookkeeping for multi-node helpers: a call inside another black box is part of it.
void Lowerer::open_blackbox(BuiltinCall& c) {
  if (builder_.blackbox >= 0) return;
  c.blackbox = int(program_.blackbox_calls.size());
  program_.blackbox_calls.push_back(BlackBoxCall{c.name, c.loc, {}});
  builder_.blackbox = c.blackbox;
}

RValue Lowerer::close_blackbox(BuiltinCall& c, RValue r) {
  if (c.blackbox >= 0) {
    program_.blackbox_calls[size_t(c.blackbox)].returns = r.s;
    builder_.blackbox = -1;
  }
  return r;
}

RValue Lowerer::lower_unary_float(BuiltinCall& c) {
  std::vector<RValue>& args = c.args;
  const size_t n = c.args.size();
  const Op op = unary_float_ops().at(c.name);
  if (n != 1 || !float_arg(c, 0)) return no_overload(c);
  RValue r{args[0].type, {}};
  const bool mesa = options_.fp_mode == FpMode::Mesa;
  for (NodeId x : args[0].s) {
    // Mesa computes exp and log through the base-2 functions (docs/MESA_FP.md §2).
    if (mesa && op == Op::Exp)
      r.s.push_back(mk(Op::Exp2, Type::F32, {mk(Op::Mul, Type::F32, {x, cf(std::bit_cast<float>(0x3fb8aa3bu))})}));
    else if (mesa && op == Op::Log)
      r.s.push_back(mk(Op::Mul, Type::F32, {mk(Op::Log2, Type::F32, {x}), cf(std::bit_cast<float>(0x3f317218u))}));
    else
      r.s.push_back(mk(op, Type::F32, {x}));
  }
  return r;
}

RValue Lowerer::lower_angle_units(BuiltinCall& c) {
  std::vector<RValue>& args = c.args;
  const std::string& name = c.name;
  const size_t n = c.args.size();
  if (n != 1 || !float_arg(c, 0)) return no_overload(c);
  NodeId k = cf(name == "radians" ? float(M_PI / 180.0) : float(180.0 / M_PI));
  RValue r{args[0].type, {}};
  for (NodeId x : args[0].s) r.s.push_back(mk(Op::Mul, Type::F32, {x, k}));
  return r;
}

RValue Lowerer::lower_abs_sign(BuiltinCall& c) {
  std::vector<RValue>& args = c.args;
  const std::string& name = c.name;
  const size_t n = c.args.size();
  if (n != 1 || !numeric_arg(c, 0) || args[0].type.base == Base::Uint) return no_overload(c);
  RValue r{args[0].type, {}};
  for (NodeId x : args[0].s) r.s.push_back(mk(name == "abs" ? Op::Abs : Op::Sign, ir_type(args[0].type.base), {x}));
  return r;
}

RValue Lowerer::lower_atan(BuiltinCall& c) {
  std::vector<RValue>& args = c.args;
  const size_t n = c.args.size();
  if (n == 1) {
    if (!float_arg(c, 0)) return no_overload(c);
    RValue r{args[0].type, {}};
    for (NodeId x : args[0].s) r.s.push_back(mk(Op::Atan, Type::F32, {x}));
    return r;
  }
  if (n != 2 || !float_arg(c, 0) || !(args[0].type == args[1].type)) return no_overload(c);
  return pairwise(c, Op::Atan2, Type::F32, args[0].type);
}

RValue Lowerer::lower_pow(BuiltinCall& c) {
  std::vector<RValue>& args = c.args;
  const size_t n = c.args.size();
  if (n != 2 || !float_arg(c, 0) || !(args[0].type == args[1].type)) return no_overload(c);
  return pairwise(c, Op::Pow, Type::F32, args[0].type);
}

RValue Lowerer::lower_mod_min_max(BuiltinCall& c) {
  std::vector<RValue>& args = c.args;
  const std::string& name = c.name;
  const size_t n = c.args.size();
  bool ok = n == 2 && (name == "mod" ? float_arg(c, 0) : numeric_arg(c, 0)) && args[1].type.base == args[0].type.base &&
            (args[1].type == args[0].type || args[1].type.is_scalar()) && args[1].type.is_scalar_or_vector();
  if (!ok) return no_overload(c);
  Op op = name == "mod" ? Op::Mod : name == "min" ? Op::Min : Op::Max;
  RValue r{args[0].type, {}};
  for (size_t k = 0; k < args[0].s.size(); ++k) r.s.push_back(mk(op, ir_type(args[0].type.base), {args[0].s[k], component(c, 1, k)}));
  return r;
}

RValue Lowerer::lower_clamp(BuiltinCall& c) {
  std::vector<RValue>& args = c.args;
  const size_t n = c.args.size();
  bool ok = n == 3 && numeric_arg(c, 0) && args[1].type == args[2].type && args[1].type.base == args[0].type.base &&
            (args[1].type == args[0].type || args[1].type.is_scalar());
  if (!ok) return no_overload(c);
  open_blackbox(c);
  Type t = ir_type(args[0].type.base);
  RValue r{args[0].type, {}};
  for (size_t k = 0; k < args[0].s.size(); ++k)
    r.s.push_back(mk(Op::Min, t, {mk(Op::Max, t, {args[0].s[k], component(c, 1, k)}), component(c, 2, k)}));
  return close_blackbox(c, r);
}

RValue Lowerer::lower_mix(BuiltinCall& c) {
  std::vector<RValue>& args = c.args;
  const size_t n = c.args.size();
  if (n != 3 || !float_arg(c, 0) || !(args[0].type == args[1].type)) return no_overload(c);
  const TypeDesc& ta = args[2].type;
  if (ta.is_scalar_or_vector() && ta.base == Base::Bool && (ta.rows == args[0].type.rows)) {
    RValue r{args[0].type, {}};
    for (size_t k = 0; k < args[0].s.size(); ++k) r.s.push_back(select_(args[2].s[k], args[1].s[k], args[0].s[k]));
    return r;
  }
  if (!(ta == args[0].type || ta == TypeDesc::scalar(Base::Float))) return no_overload(c);
  open_blackbox(c);
  RValue r{args[0].type, {}};
  NodeId one = cf(1.0f);
  for (size_t k = 0; k < args[0].s.size(); ++k) {
    NodeId a = component(c, 2, k);
    if (options_.fp_mode == FpMode::Mesa && !is_const(a)) {
      // Mesa's lowering of a mix whose weight is not a constant: x + a * (y - x) (docs/MESA_FP.md §2).
      NodeId d = mk(Op::Sub, Type::F32, {args[1].s[k], args[0].s[k]});
      r.s.push_back(mk(Op::Add, Type::F32, {args[0].s[k], mk(Op::Mul, Type::F32, {a, d})}));
      continue;
    }
    NodeId x = mk(Op::Mul, Type::F32, {args[0].s[k], mk(Op::Sub, Type::F32, {one, a})});
    NodeId y = mk(Op::Mul, Type::F32, {args[1].s[k], a});
    r.s.push_back(mk(Op::Add, Type::F32, {x, y}));
  }
  return close_blackbox(c, r);
}

RValue Lowerer::lower_step(BuiltinCall& c) {
  std::vector<RValue>& args = c.args;
  const size_t n = c.args.size();
  if (n != 2 || !float_arg(c, 1) || !(args[0].type == args[1].type || args[0].type == TypeDesc::scalar(Base::Float)))
    return no_overload(c);
  RValue r{args[1].type, {}};
  NodeId zero = cf(0.0f), one = cf(1.0f);
  for (size_t k = 0; k < args[1].s.size(); ++k)
    r.s.push_back(select_(mk(Op::Lt, Type::Bool, {args[1].s[k], component(c, 0, k)}), zero, one));
  return r;
}

RValue Lowerer::lower_smoothstep(BuiltinCall& c) {
  std::vector<RValue>& args = c.args;
  const size_t n = c.args.size();
  if (n != 3 || !float_arg(c, 2) || !(args[0].type == args[1].type) ||
      !(args[0].type == args[2].type || args[0].type == TypeDesc::scalar(Base::Float)))
    return no_overload(c);
  open_blackbox(c);
  RValue r{args[2].type, {}};
  NodeId zero = cf(0.0f), one = cf(1.0f), two = cf(2.0f), three = cf(3.0f);
  for (size_t k = 0; k < args[2].s.size(); ++k) {
    NodeId e0 = component(c, 0, k), e1 = component(c, 1, k);
    NodeId t = mk(Op::Div, Type::F32, {mk(Op::Sub, Type::F32, {args[2].s[k], e0}), mk(Op::Sub, Type::F32, {e1, e0})});
    t = mk(Op::Min, Type::F32, {mk(Op::Max, Type::F32, {t, zero}), one});
    NodeId poly = mk(Op::Sub, Type::F32, {three, mk(Op::Mul, Type::F32, {two, t})});
    // Mesa's built-in multiplies the other way round: t * (t * (3 - 2t)) (docs/MESA_FP.md §2).
    r.s.push_back(options_.fp_mode == FpMode::Mesa ? mk(Op::Mul, Type::F32, {t, mk(Op::Mul, Type::F32, {t, poly})})
                                                   : mk(Op::Mul, Type::F32, {mk(Op::Mul, Type::F32, {t, t}), poly}));
  }
  return close_blackbox(c, r);
}

RValue Lowerer::lower_isnan_isinf(BuiltinCall& c) {
  std::vector<RValue>& args = c.args;
  const std::string& name = c.name;
  const size_t n = c.args.size();
  if (n != 1 || !float_arg(c, 0)) return no_overload(c);
  RValue r{TypeDesc::vec(Base::Bool, args[0].type.rows), {}};
  for (NodeId x : args[0].s) r.s.push_back(mk(name == "isnan" ? Op::IsNan : Op::IsInf, Type::Bool, {x}));
  return r;
}

RValue Lowerer::lower_bit_casts(BuiltinCall& c) {
  std::vector<RValue>& args = c.args;
  const std::string& name = c.name;
  const size_t n = c.args.size();
  Base from = name[0] == 'f' ? Base::Float : name[0] == 'i' ? Base::Int : Base::Uint;
  Base to = name == "floatBitsToInt" ? Base::Int : name == "floatBitsToUint" ? Base::Uint : Base::Float;
  if (n != 1 || !args[0].type.is_scalar_or_vector() || args[0].type.base != from) return no_overload(c);
  RValue r{TypeDesc::vec(to, args[0].type.rows), {}};
  for (NodeId x : args[0].s) r.s.push_back(mk(Op::Bitcast, ir_type(to), {x}));
  return r;
}

RValue Lowerer::lower_geometric(BuiltinCall& c) {
  std::vector<RValue>& args = c.args;
  const std::string& name = c.name;
  const size_t n = c.args.size();
  bool two = name == "distance" || name == "dot";
  if (n != (two ? 2u : 1u) || !float_arg(c, 0) || (two && !(args[0].type == args[1].type))) return no_overload(c);
  open_blackbox(c);
  std::vector<NodeId> v = args[0].s;
  if (name == "distance")
    for (size_t k = 0; k < v.size(); ++k) v[k] = mk(Op::Sub, Type::F32, {args[0].s[k], args[1].s[k]});
  if (name == "dot") return close_blackbox(c, RValue{TypeDesc::scalar(Base::Float), {dot_nodes(v, args[1].s)}});
  if (name == "normalize") {
    NodeId inv = mk(Op::InverseSqrt, Type::F32, {dot_nodes(v, v)});
    RValue r{args[0].type, {}};
    for (NodeId x : v) r.s.push_back(mk(Op::Mul, Type::F32, {x, inv}));
    return close_blackbox(c, r);
  }
  NodeId len = v.size() == 1 ? mk(Op::Abs, Type::F32, {v[0]}) : mk(Op::Sqrt, Type::F32, {dot_nodes(v, v)});
  return close_blackbox(c, RValue{TypeDesc::scalar(Base::Float), {len}});
}

RValue Lowerer::lower_cross(BuiltinCall& c) {
  std::vector<RValue>& args = c.args;
  const size_t n = c.args.size();
  TypeDesc v3 = TypeDesc::vec(Base::Float, 3);
  if (n != 2 || !(args[0].type == v3) || !(args[1].type == v3)) return no_overload(c);
  open_blackbox(c);
  const auto& a = args[0].s;
  const auto& b = args[1].s;
  auto term = [&](int i, int j) {
    return mk(Op::Sub, Type::F32, {mk(Op::Mul, Type::F32, {a[size_t(i)], b[size_t(j)]}),
                                   mk(Op::Mul, Type::F32, {a[size_t(j)], b[size_t(i)]})});
  };
  return close_blackbox(c, RValue{v3, {term(1, 2), term(2, 0), term(0, 1)}});
}

RValue Lowerer::lower_faceforward(BuiltinCall& c) {
  std::vector<RValue>& args = c.args;
  const size_t n = c.args.size();
  if (n != 3 || !float_arg(c, 0) || !(args[0].type == args[1].type) || !(args[0].type == args[2].type)) return no_overload(c);
  open_blackbox(c);
  NodeId d = dot_nodes(args[2].s, args[1].s);
  NodeId neg = mk(Op::Lt, Type::Bool, {d, cf(0.0f)});
  RValue r{args[0].type, {}};
  for (NodeId x : args[0].s) r.s.push_back(select_(neg, x, mk(Op::Neg, Type::F32, {x})));
  return close_blackbox(c, r);
}

RValue Lowerer::lower_reflect(BuiltinCall& c) {
  std::vector<RValue>& args = c.args;
  const size_t n = c.args.size();
  if (n != 2 || !float_arg(c, 0) || !(args[0].type == args[1].type)) return no_overload(c);
  open_blackbox(c);
  NodeId d2 = mk(Op::Mul, Type::F32, {cf(2.0f), dot_nodes(args[1].s, args[0].s)});
  RValue r{args[0].type, {}};
  for (size_t k = 0; k < args[0].s.size(); ++k)
    r.s.push_back(mk(Op::Sub, Type::F32, {args[0].s[k], mk(Op::Mul, Type::F32, {d2, args[1].s[k]})}));
  return close_blackbox(c, r);
}

RValue Lowerer::lower_refract(BuiltinCall& c) {
  std::vector<RValue>& args = c.args;
  const size_t n = c.args.size();
  if (n != 3 || !float_arg(c, 0) || !(args[0].type == args[1].type) || !(args[2].type == TypeDesc::scalar(Base::Float)))
    return no_overload(c);
  open_blackbox(c);
  NodeId eta = args[2].s[0];
  NodeId d = dot_nodes(args[1].s, args[0].s);
  NodeId one = cf(1.0f);
  NodeId k = mk(Op::Sub, Type::F32, {one, mk(Op::Mul, Type::F32, {mk(Op::Mul, Type::F32, {eta, eta}),
                                                                  mk(Op::Sub, Type::F32, {one, mk(Op::Mul, Type::F32, {d, d})})})});
  NodeId tir = mk(Op::Lt, Type::Bool, {k, cf(0.0f)});
  NodeId f = mk(Op::Add, Type::F32, {mk(Op::Mul, Type::F32, {eta, d}), mk(Op::Sqrt, Type::F32, {k})});
  RValue r{args[0].type, {}};
  for (size_t c = 0; c < args[0].s.size(); ++c) {
    NodeId v = mk(Op::Sub, Type::F32, {mk(Op::Mul, Type::F32, {eta, args[0].s[c]}), mk(Op::Mul, Type::F32, {f, args[1].s[c]})});
    r.s.push_back(select_(tir, cf(0.0f), v));
  }
  return close_blackbox(c, r);
}

RValue Lowerer::lower_matrix_comp_mult(BuiltinCall& c) {
  std::vector<RValue>& args = c.args;
  const size_t n = c.args.size();
  if (n != 2 || !args[0].type.is_matrix() || !(args[0].type == args[1].type)) return no_overload(c);
  open_blackbox(c);
  return close_blackbox(c, pairwise(c, Op::Mul, Type::F32, args[0].type));
}

RValue Lowerer::lower_outer_product(BuiltinCall& c) {
  std::vector<RValue>& args = c.args;
  const size_t n = c.args.size();
  const SourceLoc loc = c.loc;
  if (n != 2 || !float_arg(c, 0) || !float_arg(c, 1) || args[0].type.is_scalar() || args[1].type.is_scalar()) return no_overload(c);
  if (args[0].type.rows != args[1].type.rows) {
    diags_.error(loc, "outerProduct of vectors of different sizes needs non-square matrices, which are not supported");
    return error_value();
  }
  open_blackbox(c);
  int rows = args[0].type.rows, cols = args[1].type.rows;
  RValue r{TypeDesc::mat(cols, rows), {}};
  for (int c = 0; c < cols; ++c)
    for (int row = 0; row < rows; ++row) r.s.push_back(mk(Op::Mul, Type::F32, {args[0].s[size_t(row)], args[1].s[size_t(c)]}));
  return close_blackbox(c, r);
}

RValue Lowerer::lower_square_matrix_functions(BuiltinCall& c) {
  std::vector<RValue>& args = c.args;
  const std::string& name = c.name;
  const size_t n = c.args.size();
  if (n != 1 || !args[0].type.is_matrix() || args[0].type.rows != args[0].type.cols) return no_overload(c);
  open_blackbox(c);
  int dim = args[0].type.rows;
  const auto& m = args[0].s;
  if (name == "transpose") {
    RValue r{args[0].type, {}};
    for (int c = 0; c < dim; ++c)
      for (int row = 0; row < dim; ++row) r.s.push_back(m[size_t(row * dim + c)]);
    return close_blackbox(c, r);
  }
  NodeId det = determinant_nodes(m, dim);
  if (name == "determinant") return close_blackbox(c, RValue{TypeDesc::scalar(Base::Float), {det}});
  NodeId inv_det = mk(Op::Div, Type::F32, {cf(1.0f), det});
  RValue r{args[0].type, {}};
  for (int c = 0; c < dim; ++c)
    for (int row = 0; row < dim; ++row) {
      // inverse[c][row] = cofactor of element (column row, row c) / det
      std::vector<NodeId> minor;
      for (int cc = 0; cc < dim; ++cc)
        for (int rr = 0; rr < dim; ++rr)
          if (cc != row && rr != c) minor.push_back(m[size_t(cc * dim + rr)]);
      NodeId cof = determinant_nodes(minor, dim - 1);
      if ((c + row) % 2) cof = mk(Op::Neg, Type::F32, {cof});
      r.s.push_back(mk(Op::Mul, Type::F32, {cof, inv_det}));
    }
  return close_blackbox(c, r);
}

RValue Lowerer::lower_vector_comparisons(BuiltinCall& c) {
  std::vector<RValue>& args = c.args;
  const std::string& name = c.name;
  const size_t n = c.args.size();
  bool eq = name == "equal" || name == "notEqual";
  if (n != 2 || !args[0].type.is_vector() || !(args[0].type == args[1].type) ||
      (!eq && !args[0].type.is_numeric_base()))
    return no_overload(c);
  Op op = name == "lessThan" ? Op::Lt : name == "lessThanEqual" ? Op::Le : name == "greaterThan" ? Op::Gt
        : name == "greaterThanEqual" ? Op::Ge : name == "equal" ? Op::Eq : Op::Ne;
  return pairwise(c, op, Type::Bool, TypeDesc::vec(Base::Bool, args[0].type.rows));
}

RValue Lowerer::lower_bool_vector_functions(BuiltinCall& c) {
  std::vector<RValue>& args = c.args;
  const std::string& name = c.name;
  const size_t n = c.args.size();
  if (n != 1 || !args[0].type.is_vector() || args[0].type.base != Base::Bool) return no_overload(c);
  if (name == "not") {
    RValue r{args[0].type, {}};
    for (NodeId x : args[0].s) r.s.push_back(not_(x));
    return r;
  }
  NodeId acc = args[0].s[0];
  for (size_t k = 1; k < args[0].s.size(); ++k) acc = name == "any" ? or_(acc, args[0].s[k]) : and_(acc, args[0].s[k]);
  return RValue{TypeDesc::scalar(Base::Bool), {acc}};
}

RValue Lowerer::lower_texture_size_call(BuiltinCall& c) {
  return texture_size(c.args, c.loc);
}

RValue Lowerer::lower_texture_lookup(BuiltinCall& c) {
  std::vector<RValue>& args = c.args;
  const std::string& name = c.name;
  const size_t n = c.args.size();
  const SourceLoc loc = c.loc;
  if (n >= 1 && args[0].type.base == Base::Sampler) open_blackbox(c);
  RValue r = name == "texelFetch" ? texel_fetch(args, loc) : texture_call(name, args, loc);
  if (!r.ok()) {
    if (c.blackbox >= 0) {
      program_.blackbox_calls.pop_back();
      builder_.blackbox = -1;
    }
    return r;
  }
  return close_blackbox(c, r);
}

}  // namespace st
