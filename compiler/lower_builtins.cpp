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

const std::unordered_set<std::string>& other_builtins() {
  static const std::unordered_set<std::string> s = {
      "radians", "degrees", "atan", "pow", "abs", "sign", "mod", "min", "max", "clamp", "mix", "step",
      "smoothstep", "isnan", "isinf", "floatBitsToInt", "floatBitsToUint", "intBitsToFloat",
      "uintBitsToFloat", "length", "distance", "dot", "cross", "normalize", "faceforward", "reflect",
      "refract", "matrixCompMult", "outerProduct", "transpose", "determinant", "inverse", "lessThan",
      "lessThanEqual", "greaterThan", "greaterThanEqual", "equal", "notEqual", "any", "all", "not",
      "texture", "textureLod", "textureProj", "textureOffset",
      "dFdx", "dFdy", "fwidth", "modf",
      // recognised only to say they are not supported
      "texelFetch", "textureSize", "textureGrad",
      "texture2D", "frexp", "ldexp", "packUnorm2x16", "unpackUnorm2x16", "packHalf2x16",
      "unpackHalf2x16", "packSnorm2x16", "unpackSnorm2x16", "fma"};
  return s;
}

}  // namespace

bool Lowerer::is_builtin_function(const std::string& name) const {
  return unary_float_ops().count(name) || other_builtins().count(name);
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
  // Each refusal says why: not in the language Shadertoy compiles (WebGL 2's GLSL ES 3.00),
  // or in it but not implemented here.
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
  if (const auto it = kUnsupported.find(name); it != kUnsupported.end()) {
    diags_.error(loc, "built-in '" + name + "' " + it->second);
    return error_value();
  }
  const size_t n = args.size();
  auto genF = [&](size_t i) { return i < n && args[i].type.is_scalar_or_vector() && args[i].type.base == Base::Float; };
  auto genNum = [&](size_t i) { return i < n && args[i].type.is_scalar_or_vector() && args[i].type.is_numeric_base(); };
  auto fail = [&]() { return builtin_error(name, args, loc); };
  auto comp = [&](size_t i, size_t k) { return args[i].type.is_scalar() ? args[i].s[0] : args[i].s[k]; };
  // Black-box bookkeeping for multi-node helpers.
  int bb = -1;
  auto begin_bb = [&]() {
    if (builder_.blackbox >= 0) return;
    bb = int(program_.blackbox_calls.size());
    program_.blackbox_calls.push_back(BlackBoxCall{name, loc, {}});
    builder_.blackbox = bb;
  };
  auto done = [&](RValue r) {
    if (bb >= 0) {
      program_.blackbox_calls[size_t(bb)].returns = r.s;
      builder_.blackbox = -1;
    }
    return r;
  };

  auto uf = unary_float_ops().find(name);
  if (uf != unary_float_ops().end()) {
    if (n != 1 || !genF(0)) return fail();
    RValue r{args[0].type, {}};
    const bool mesa = options_.fp_mode == FpMode::Mesa;
    for (NodeId x : args[0].s) {
      // Mesa computes exp and log through the base-2 functions (docs/MESA_FP.md §2).
      if (mesa && uf->second == Op::Exp)
        r.s.push_back(mk(Op::Exp2, Type::F32, {mk(Op::Mul, Type::F32, {x, cf(std::bit_cast<float>(0x3fb8aa3bu))})}));
      else if (mesa && uf->second == Op::Log)
        r.s.push_back(mk(Op::Mul, Type::F32, {mk(Op::Log2, Type::F32, {x}), cf(std::bit_cast<float>(0x3f317218u))}));
      else
        r.s.push_back(mk(uf->second, Type::F32, {x}));
    }
    return r;
  }
  if (name == "radians" || name == "degrees") {
    if (n != 1 || !genF(0)) return fail();
    NodeId k = cf(name == "radians" ? float(M_PI / 180.0) : float(180.0 / M_PI));
    RValue r{args[0].type, {}};
    for (NodeId x : args[0].s) r.s.push_back(mk(Op::Mul, Type::F32, {x, k}));
    return r;
  }
  if (name == "abs" || name == "sign") {
    if (n != 1 || !genNum(0) || args[0].type.base == Base::Uint) return fail();
    RValue r{args[0].type, {}};
    for (NodeId x : args[0].s) r.s.push_back(mk(name == "abs" ? Op::Abs : Op::Sign, ir_type(args[0].type.base), {x}));
    return r;
  }
  if (name == "atan") {
    if (n == 1) {
      if (!genF(0)) return fail();
      RValue r{args[0].type, {}};
      for (NodeId x : args[0].s) r.s.push_back(mk(Op::Atan, Type::F32, {x}));
      return r;
    }
    if (n != 2 || !genF(0) || !(args[0].type == args[1].type)) return fail();
    RValue r{args[0].type, {}};
    for (size_t k = 0; k < args[0].s.size(); ++k) r.s.push_back(mk(Op::Atan2, Type::F32, {args[0].s[k], args[1].s[k]}));
    return r;
  }
  if (name == "pow") {
    if (n != 2 || !genF(0) || !(args[0].type == args[1].type)) return fail();
    RValue r{args[0].type, {}};
    for (size_t k = 0; k < args[0].s.size(); ++k) r.s.push_back(mk(Op::Pow, Type::F32, {args[0].s[k], args[1].s[k]}));
    return r;
  }
  if (name == "mod" || name == "min" || name == "max") {
    bool ok = n == 2 && (name == "mod" ? genF(0) : genNum(0)) && args[1].type.base == args[0].type.base &&
              (args[1].type == args[0].type || args[1].type.is_scalar()) && args[1].type.is_scalar_or_vector();
    if (!ok) return fail();
    Op op = name == "mod" ? Op::Mod : name == "min" ? Op::Min : Op::Max;
    RValue r{args[0].type, {}};
    for (size_t k = 0; k < args[0].s.size(); ++k) r.s.push_back(mk(op, ir_type(args[0].type.base), {args[0].s[k], comp(1, k)}));
    return r;
  }
  if (name == "clamp") {
    bool ok = n == 3 && genNum(0) && args[1].type == args[2].type && args[1].type.base == args[0].type.base &&
              (args[1].type == args[0].type || args[1].type.is_scalar());
    if (!ok) return fail();
    begin_bb();
    Type t = ir_type(args[0].type.base);
    RValue r{args[0].type, {}};
    for (size_t k = 0; k < args[0].s.size(); ++k)
      r.s.push_back(mk(Op::Min, t, {mk(Op::Max, t, {args[0].s[k], comp(1, k)}), comp(2, k)}));
    return done(r);
  }
  if (name == "mix") {
    if (n != 3 || !genF(0) || !(args[0].type == args[1].type)) return fail();
    const TypeDesc& ta = args[2].type;
    if (ta.is_scalar_or_vector() && ta.base == Base::Bool && (ta.rows == args[0].type.rows)) {
      RValue r{args[0].type, {}};
      for (size_t k = 0; k < args[0].s.size(); ++k) r.s.push_back(select_(args[2].s[k], args[1].s[k], args[0].s[k]));
      return r;
    }
    if (!(ta == args[0].type || ta == TypeDesc::scalar(Base::Float))) return fail();
    begin_bb();
    RValue r{args[0].type, {}};
    NodeId one = cf(1.0f);
    for (size_t k = 0; k < args[0].s.size(); ++k) {
      NodeId a = comp(2, k);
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
    return done(r);
  }
  if (name == "step") {
    if (n != 2 || !genF(1) || !(args[0].type == args[1].type || args[0].type == TypeDesc::scalar(Base::Float)))
      return fail();
    RValue r{args[1].type, {}};
    NodeId zero = cf(0.0f), one = cf(1.0f);
    for (size_t k = 0; k < args[1].s.size(); ++k)
      r.s.push_back(select_(mk(Op::Lt, Type::Bool, {args[1].s[k], comp(0, k)}), zero, one));
    return r;
  }
  if (name == "smoothstep") {
    if (n != 3 || !genF(2) || !(args[0].type == args[1].type) ||
        !(args[0].type == args[2].type || args[0].type == TypeDesc::scalar(Base::Float)))
      return fail();
    begin_bb();
    RValue r{args[2].type, {}};
    NodeId zero = cf(0.0f), one = cf(1.0f), two = cf(2.0f), three = cf(3.0f);
    for (size_t k = 0; k < args[2].s.size(); ++k) {
      NodeId e0 = comp(0, k), e1 = comp(1, k);
      NodeId t = mk(Op::Div, Type::F32, {mk(Op::Sub, Type::F32, {args[2].s[k], e0}), mk(Op::Sub, Type::F32, {e1, e0})});
      t = mk(Op::Min, Type::F32, {mk(Op::Max, Type::F32, {t, zero}), one});
      NodeId poly = mk(Op::Sub, Type::F32, {three, mk(Op::Mul, Type::F32, {two, t})});
      // Mesa's built-in multiplies the other way round: t * (t * (3 - 2t)) (docs/MESA_FP.md §2).
      r.s.push_back(options_.fp_mode == FpMode::Mesa ? mk(Op::Mul, Type::F32, {t, mk(Op::Mul, Type::F32, {t, poly})})
                                                     : mk(Op::Mul, Type::F32, {mk(Op::Mul, Type::F32, {t, t}), poly}));
    }
    return done(r);
  }
  if (name == "isnan" || name == "isinf") {
    if (n != 1 || !genF(0)) return fail();
    RValue r{TypeDesc::vec(Base::Bool, args[0].type.rows), {}};
    for (NodeId x : args[0].s) r.s.push_back(mk(name == "isnan" ? Op::IsNan : Op::IsInf, Type::Bool, {x}));
    return r;
  }
  if (name == "floatBitsToInt" || name == "floatBitsToUint" || name == "intBitsToFloat" || name == "uintBitsToFloat") {
    Base from = name[0] == 'f' ? Base::Float : name[0] == 'i' ? Base::Int : Base::Uint;
    Base to = name == "floatBitsToInt" ? Base::Int : name == "floatBitsToUint" ? Base::Uint : Base::Float;
    if (n != 1 || !args[0].type.is_scalar_or_vector() || args[0].type.base != from) return fail();
    RValue r{TypeDesc::vec(to, args[0].type.rows), {}};
    for (NodeId x : args[0].s) r.s.push_back(mk(Op::Bitcast, ir_type(to), {x}));
    return r;
  }
  if (name == "length" || name == "distance" || name == "dot" || name == "normalize") {
    bool two = name == "distance" || name == "dot";
    if (n != (two ? 2u : 1u) || !genF(0) || (two && !(args[0].type == args[1].type))) return fail();
    begin_bb();
    std::vector<NodeId> v = args[0].s;
    if (name == "distance")
      for (size_t k = 0; k < v.size(); ++k) v[k] = mk(Op::Sub, Type::F32, {args[0].s[k], args[1].s[k]});
    if (name == "dot") return done(RValue{TypeDesc::scalar(Base::Float), {dot_nodes(v, args[1].s)}});
    if (name == "normalize") {
      NodeId inv = mk(Op::InverseSqrt, Type::F32, {dot_nodes(v, v)});
      RValue r{args[0].type, {}};
      for (NodeId x : v) r.s.push_back(mk(Op::Mul, Type::F32, {x, inv}));
      return done(r);
    }
    NodeId len = v.size() == 1 ? mk(Op::Abs, Type::F32, {v[0]}) : mk(Op::Sqrt, Type::F32, {dot_nodes(v, v)});
    return done(RValue{TypeDesc::scalar(Base::Float), {len}});
  }
  if (name == "cross") {
    TypeDesc v3 = TypeDesc::vec(Base::Float, 3);
    if (n != 2 || !(args[0].type == v3) || !(args[1].type == v3)) return fail();
    begin_bb();
    const auto& a = args[0].s;
    const auto& b = args[1].s;
    auto term = [&](int i, int j) {
      return mk(Op::Sub, Type::F32, {mk(Op::Mul, Type::F32, {a[size_t(i)], b[size_t(j)]}),
                                     mk(Op::Mul, Type::F32, {a[size_t(j)], b[size_t(i)]})});
    };
    return done(RValue{v3, {term(1, 2), term(2, 0), term(0, 1)}});
  }
  if (name == "faceforward") {
    if (n != 3 || !genF(0) || !(args[0].type == args[1].type) || !(args[0].type == args[2].type)) return fail();
    begin_bb();
    NodeId d = dot_nodes(args[2].s, args[1].s);
    NodeId neg = mk(Op::Lt, Type::Bool, {d, cf(0.0f)});
    RValue r{args[0].type, {}};
    for (NodeId x : args[0].s) r.s.push_back(select_(neg, x, mk(Op::Neg, Type::F32, {x})));
    return done(r);
  }
  if (name == "reflect") {
    if (n != 2 || !genF(0) || !(args[0].type == args[1].type)) return fail();
    begin_bb();
    NodeId d2 = mk(Op::Mul, Type::F32, {cf(2.0f), dot_nodes(args[1].s, args[0].s)});
    RValue r{args[0].type, {}};
    for (size_t k = 0; k < args[0].s.size(); ++k)
      r.s.push_back(mk(Op::Sub, Type::F32, {args[0].s[k], mk(Op::Mul, Type::F32, {d2, args[1].s[k]})}));
    return done(r);
  }
  if (name == "refract") {
    if (n != 3 || !genF(0) || !(args[0].type == args[1].type) || !(args[2].type == TypeDesc::scalar(Base::Float)))
      return fail();
    begin_bb();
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
    return done(r);
  }
  if (name == "matrixCompMult") {
    if (n != 2 || !args[0].type.is_matrix() || !(args[0].type == args[1].type)) return fail();
    begin_bb();
    RValue r{args[0].type, {}};
    for (size_t k = 0; k < args[0].s.size(); ++k) r.s.push_back(mk(Op::Mul, Type::F32, {args[0].s[k], args[1].s[k]}));
    return done(r);
  }
  if (name == "outerProduct") {
    if (n != 2 || !genF(0) || !genF(1) || args[0].type.is_scalar() || args[1].type.is_scalar()) return fail();
    if (args[0].type.rows != args[1].type.rows) {
      diags_.error(loc, "outerProduct of vectors of different sizes needs non-square matrices, which are not supported");
      return error_value();
    }
    begin_bb();
    int rows = args[0].type.rows, cols = args[1].type.rows;
    RValue r{TypeDesc::mat(cols, rows), {}};
    for (int c = 0; c < cols; ++c)
      for (int row = 0; row < rows; ++row) r.s.push_back(mk(Op::Mul, Type::F32, {args[0].s[size_t(row)], args[1].s[size_t(c)]}));
    return done(r);
  }
  if (name == "transpose" || name == "determinant" || name == "inverse") {
    if (n != 1 || !args[0].type.is_matrix() || args[0].type.rows != args[0].type.cols) return fail();
    begin_bb();
    int dim = args[0].type.rows;
    const auto& m = args[0].s;
    if (name == "transpose") {
      RValue r{args[0].type, {}};
      for (int c = 0; c < dim; ++c)
        for (int row = 0; row < dim; ++row) r.s.push_back(m[size_t(row * dim + c)]);
      return done(r);
    }
    NodeId det = determinant_nodes(m, dim);
    if (name == "determinant") return done(RValue{TypeDesc::scalar(Base::Float), {det}});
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
    return done(r);
  }
  if (name == "lessThan" || name == "lessThanEqual" || name == "greaterThan" || name == "greaterThanEqual" ||
      name == "equal" || name == "notEqual") {
    bool eq = name == "equal" || name == "notEqual";
    if (n != 2 || !args[0].type.is_vector() || !(args[0].type == args[1].type) ||
        (!eq && !args[0].type.is_numeric_base()))
      return fail();
    Op op = name == "lessThan" ? Op::Lt : name == "lessThanEqual" ? Op::Le : name == "greaterThan" ? Op::Gt
          : name == "greaterThanEqual" ? Op::Ge : name == "equal" ? Op::Eq : Op::Ne;
    RValue r{TypeDesc::vec(Base::Bool, args[0].type.rows), {}};
    for (size_t k = 0; k < args[0].s.size(); ++k) r.s.push_back(mk(op, Type::Bool, {args[0].s[k], args[1].s[k]}));
    return r;
  }
  if (name == "any" || name == "all" || name == "not") {
    if (n != 1 || !args[0].type.is_vector() || args[0].type.base != Base::Bool) return fail();
    if (name == "not") {
      RValue r{args[0].type, {}};
      for (NodeId x : args[0].s) r.s.push_back(not_(x));
      return r;
    }
    NodeId acc = args[0].s[0];
    for (size_t k = 1; k < args[0].s.size(); ++k) acc = name == "any" ? or_(acc, args[0].s[k]) : and_(acc, args[0].s[k]);
    return RValue{TypeDesc::scalar(Base::Bool), {acc}};
  }
  if (name == "textureSize") return texture_size(args, loc);
  if (name == "texture" || name == "textureLod" || name == "textureProj" || name == "textureOffset" ||
      name == "texelFetch") {
    if (n >= 1 && args[0].type.base == Base::Sampler) begin_bb();
    RValue r = name == "texelFetch" ? texel_fetch(args, loc) : texture_call(name, args, loc);
    if (!r.ok()) {
      if (bb >= 0) {
        program_.blackbox_calls.pop_back();
        builder_.blackbox = -1;
      }
      return r;
    }
    return done(r);
  }
  return fail();
}

}  // namespace st
