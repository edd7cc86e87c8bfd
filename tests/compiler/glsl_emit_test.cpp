// compiler/glsl_emit.h against our own compiler and against Mesa.
//
// GlslEmitRoundTrip: every shader we have (shaders/, shaders/conformance/, the golden ones)
// compiled, written back out and compiled again gives the same outputs bit for bit under the
// reference interpreter, at a grid of pixels with varied uniforms, per-pixel inputs and
// textures. GlslEmit.EveryOpAndAwkwardConstantRoundTripsBitExactly: the same for a program
// built by hand that holds every op on every type it takes and the constants without a plain
// literal, which no shader produces all of. GlslEmitMesa: the emitted conformance shaders
// render in Mesa (llvmpipe) and agree with our interpreter's render of the original as well
// as Mesa's render of the original does. GlslEmit.RefusesWhatGlslCannotSay: the errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "compiler/compile.h"
#include "compiler/glsl_emit.h"
#include "compiler/interpreter.h"
#include "tests/tools/conformance_grid.h"
#include "tests/tools/conformance_suite.h"
#include "tests/tools/mesa_oracle.h"

namespace st {
namespace {

namespace fs = std::filesystem;

struct Shader {
  std::string path;
  FpMode fp_mode = FpMode::Strict;
};

void PrintTo(const Shader& s, std::ostream* os) { *os << s.path; }

std::vector<Shader> every_shader() {
  std::vector<Shader> shaders;
  for (const std::string& path : tools::conformance_shaders())
    shaders.push_back({path, tools::shows_mesa_fp(path) ? FpMode::Mesa : FpMode::Strict});
  for (const char* dir : {"shaders", "tests/compiler/golden"}) {
    std::vector<std::string> paths;
    for (const auto& e : fs::directory_iterator(fs::path(SHADETRACE_SOURCE_DIR) / dir))
      if (e.path().extension() == ".glsl") paths.push_back(e.path().string());
    std::sort(paths.begin(), paths.end());
    for (const std::string& p : paths) shaders.push_back({p, FpMode::Strict});
  }
  return shaders;
}

std::string shader_name(const testing::TestParamInfo<Shader>& info) {
  const fs::path p(info.param.path);
  return p.parent_path().filename().string() + "_" + p.stem().string();
}

// The emitted text compiled as the emitter asks (strict: the graph already holds its own
// mode's rewrites).
Program recompile(const std::string& text) {
  CompileResult r = compile_source(text, "emitted.glsl");
  EXPECT_TRUE(r.ok()) << r.format_diagnostics();
  return r.ok() ? std::move(*r.program) : Program{};
}

// Plausible uniforms and per-pixel inputs for sample k of frame f: two frames with other
// times, resolutions and mouse states, rays and hit data that vary from pixel to pixel, hits
// and misses, and the quad parity of the pixel that fragCoord lies in (as the renderer gives
// it: the samples stay inside their pixels).
struct Sample {
  float frag[2];
  int frame;
  int k;
};

float wobble(int k, int salt) { return float(std::sin(double(k) * 1.618 + double(salt) * 2.399)); }

Value input_value(const InputSlot& s, const Sample& p) {
  const int c = s.component;
  const float w = wobble(p.k, c + 7 * int(s.name.size()));
  switch (s.kind) {
    case InputKind::FragCoord: return Value::f(p.frag[c]);
    case InputKind::QuadParity: return Value::f(float(int(std::floor(p.frag[c])) & 1));
    case InputKind::Uniform:
      if (s.name == "iResolution") {
        const float size[2][3] = {{960.0f, 640.0f, 1.0f}, {1280.0f, 720.0f, 1.0f}};
        return Value::f(size[p.frame][c]);
      }
      if (s.name == "iTime") return Value::f(p.frame ? 23.45f : 1.7f);
      if (s.name == "iTimeDelta") return Value::f(1.0f / 60.0f);
      if (s.name == "iFrame") return Value::i(p.frame ? 137 : 0);
      if (s.name == "iMouse") {
        const float mouse[2][4] = {{0.0f, 0.0f, 0.0f, 0.0f}, {312.5f, 207.25f, 300.0f, -200.0f}};
        return Value::f(mouse[p.frame][c]);
      }
      if (s.name.rfind("iChannelResolution[", 0) == 0) {
        const float size[2][3] = {{256.0f, 256.0f, 1.0f}, {512.0f, 128.0f, 1.0f}};
        return Value::f(size[p.frame][c]);
      }
      break;
    case InputKind::PerPixel:
      if (s.name == "hitMask") return Value::f((p.k + p.frame) % 3 ? 1.0f : 0.0f);
      if (s.name == "hitDistance") return Value::f(2.0f + 1.5f * w);
      if (s.name == "hitUV") return Value::f(0.5f + 0.45f * w);
      if (s.name == "rayOrigin") return Value::f(c == 2 ? -3.0f + w : 0.3f * w);
      if (s.name == "rayDir" || s.name == "hitNormal" || s.name == "lightDir") {
        const float v[3] = {0.4f * wobble(p.k, 1), 0.4f * wobble(p.k, 2), 0.8f};
        const float inv = 1.0f / std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        return Value::f((s.name == "hitNormal" ? -v[c] : v[c]) * inv);
      }
      return Value::f(2.0f * w);  // hitPosition
  }
  ADD_FAILURE() << "no test value for input " << s.name;
  return {};
}

// The same deterministic "texture" for both programs, a function of everything a lookup
// passes, so that a lookup with other coordinates, level or channel reads another value.
float texture_value(int channel, int component, float u, float v, float lod, bool fetch) {
  const double x = double(u) * 12.9898 + double(v) * 78.233 + double(lod) * 3.7 + channel * 0.71 +
                   component * 0.173 + (fetch ? 0.5 : 0.0);
  const double s = std::sin(x) * 43758.5453;
  return float(s - std::floor(s));
}

std::vector<Sample> samples() {
  std::vector<Sample> out;
  int k = 0;
  for (int frame = 0; frame < 2; ++frame)
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < 6; ++i, ++k) {
        // Mixed pixel parities; the sample inside its pixel, off the centre.
        const float x = float(37 + 151 * i) + 0.5f + 0.3f * wobble(k, 11);
        const float y = float(23 + 103 * j) + 0.5f + 0.3f * wobble(k, 13);
        out.push_back({{x, y}, frame, k});
      }
  return out;
}

std::vector<Value> inputs_of(const Program& p, const Sample& s) {
  std::vector<Value> values;
  for (const InputSlot& slot : p.inputs) values.push_back(input_value(slot, s));
  return values;
}

bool same(Value a, Value b) { return a == b || (std::isnan(a.as_f()) && std::isnan(b.as_f())); }

// Every output component of `b` equals `a`'s at every sample, NaN matching NaN.
void expect_same_outputs(const Program& a, const Program& b, const std::vector<std::vector<Value>>& a_inputs,
                         const std::vector<std::vector<Value>>& b_inputs) {
  ASSERT_EQ(a.outputs.size(), b.outputs.size());
  for (size_t s = 0; s < a_inputs.size(); ++s) {
    const std::vector<Value> va = interpret(a.graph, a_inputs[s], texture_value);
    const std::vector<Value> vb = interpret(b.graph, b_inputs[s], texture_value);
    for (const Output& oa : a.outputs) {
      const Output* ob = b.find_output(oa.name);
      ASSERT_NE(ob, nullptr) << oa.name;
      ASSERT_EQ(oa.components.size(), ob->components.size()) << oa.name;
      for (size_t c = 0; c < oa.components.size(); ++c) {
        const Value x = va[oa.components[c]], y = vb[ob->components[c]];
        ASSERT_TRUE(same(x, y)) << oa.name << "[" << c << "] at sample " << s << ": " << x.as_f() << " (0x" << std::hex
                                << x.bits << ") became " << y.as_f() << " (0x" << y.bits << std::dec << ")";
      }
    }
  }
}

class GlslEmitRoundTrip : public testing::TestWithParam<Shader> {};

TEST_P(GlslEmitRoundTrip, EmittedShaderComputesTheSameBitsAsTheOriginal) {
  CompileOptions options;
  options.fp_mode = GetParam().fp_mode;
  CompileResult original = compile_file(GetParam().path, options);
  ASSERT_TRUE(original.ok()) << original.format_diagnostics();
  const std::string text = emit_glsl(*original.program, {{"emitted from " + GetParam().path}});
  const Program again = recompile(text);
  ASSERT_FALSE(again.outputs.empty()) << text.substr(0, 2000);

  std::vector<std::vector<Value>> a, b;
  for (const Sample& s : samples()) {
    a.push_back(inputs_of(*original.program, s));
    b.push_back(inputs_of(again, s));
  }
  expect_same_outputs(*original.program, again, a, b);
}

INSTANTIATE_TEST_SUITE_P(glsl_emit, GlslEmitRoundTrip, testing::ValuesIn(every_shader()), shader_name);

// ---- Every op, by hand ------------------------------------------------------------------

// A program whose outputs r0, r1, ... are every op on every operand type it takes, over
// operands read from uniforms (so that nothing folds), plus constants without a plain
// literal. Non-float results reach a float output bit for bit (bitcast) or as 0/1 (bool).
class EveryOpProgram {
 public:
  EveryOpProgram() : b_(p_.graph) {
    b_.fold_constants = false;
    Output color{"fragColor", {}, {}};
    f_ = {in("iTime", 0, Type::F32), in("iMouse", 0, Type::F32), in("iMouse", 1, Type::F32),
          in("fragCoord", 0, Type::F32, InputKind::FragCoord)};
    i_ = {in("iFrame", 0, Type::I32), mk(Op::Bitcast, Type::I32, {f_[1]}), mk(Op::Bitcast, Type::I32, {f_[2]})};
    u_ = {mk(Op::Bitcast, Type::U32, {f_[1]}), mk(Op::Convert, Type::U32, {i_[0]}), mk(Op::Bitcast, Type::U32, {f_[3]})};
    b2_ = {mk(Op::Lt, Type::Bool, {f_[0], f_[1]}), mk(Op::Ne, Type::Bool, {i_[0], i_[1]})};
    for (int c = 0; c < 4; ++c) color.components.push_back(f_[size_t(c) % f_.size()]);
    p_.outputs.push_back(color);
  }

  Program build() {
    const Op arithmetic[] = {Op::Add, Op::Sub, Op::Mul, Op::Div, Op::Mod, Op::Min, Op::Max};
    const Op unary_arithmetic[] = {Op::Neg, Op::Abs, Op::Sign};
    const Op float_unary[] = {Op::Floor, Op::Ceil, Op::Trunc, Op::Round, Op::RoundEven, Op::Fract, Op::Sqrt,
                              Op::InverseSqrt, Op::Exp, Op::Exp2, Op::Log, Op::Log2, Op::Sin, Op::Cos, Op::Tan,
                              Op::Asin, Op::Acos, Op::Atan, Op::Sinh, Op::Cosh, Op::Tanh, Op::Asinh, Op::Acosh,
                              Op::Atanh, Op::IsNan, Op::IsInf};
    const Op compare[] = {Op::Lt, Op::Le, Op::Gt, Op::Ge, Op::Eq, Op::Ne};
    for (const std::vector<NodeId>* v : {&f_, &i_, &u_}) {
      const Type t = g()[(*v)[0]].type;
      for (Op op : arithmetic) {
        out(mk(op, t, {(*v)[0], (*v)[1]}));
        out(mk(op, t, {(*v)[2], (*v)[1]}));
      }
      for (Op op : unary_arithmetic) {
        out(mk(op, t, {(*v)[1]}));
        out(mk(op, t, {(*v)[2]}));
      }
      for (Op op : compare) {
        out(mk(op, Type::Bool, {(*v)[0], (*v)[1]}));
        out(mk(op, Type::Bool, {(*v)[1], (*v)[2]}));
      }
      out(mk(Op::Select, t, {b2_[0], (*v)[0], (*v)[1]}));
      for (Type to : {Type::F32, Type::I32, Type::U32, Type::Bool}) out(mk(Op::Convert, to, {(*v)[1]}));
    }
    for (Op op : float_unary)
      for (NodeId x : f_) out(mk(op, op == Op::IsNan || op == Op::IsInf ? Type::Bool : Type::F32, {x}));
    for (Op op : {Op::Pow, Op::Atan2}) {
      out(mk(op, Type::F32, {f_[0], f_[1]}));
      out(mk(op, Type::F32, {f_[2], f_[3]}));
    }
    for (const std::vector<NodeId>* v : {&i_, &u_}) {
      const Type t = g()[(*v)[0]].type;
      for (Op op : {Op::BitAnd, Op::BitOr, Op::BitXor}) out(mk(op, t, {(*v)[1], (*v)[2]}));
      out(mk(Op::BitNot, t, {(*v)[1]}));
      for (Op op : {Op::Shl, Op::Shr})
        for (NodeId count : {i_[0], u_[1], i_[2]}) out(mk(op, t, {(*v)[1], count}));
    }
    for (Op op : {Op::And, Op::Or, Op::Xor, Op::Eq, Op::Ne}) out(mk(op, Type::Bool, {b2_[0], b2_[1]}));
    out(mk(Op::Not, Type::Bool, {b2_[0]}));
    out(mk(Op::Select, Type::Bool, {b2_[1], b2_[0], mk(Op::Not, Type::Bool, {b2_[0]})}));
    const std::pair<Type, Type> casts[] = {{Type::F32, Type::I32}, {Type::F32, Type::U32}, {Type::I32, Type::F32},
                                           {Type::U32, Type::F32}, {Type::I32, Type::U32}, {Type::U32, Type::I32},
                                           {Type::F32, Type::F32}};
    for (auto [from, to] : casts) out(mk(Op::Bitcast, to, {from == Type::F32 ? f_[1] : from == Type::I32 ? i_[1] : u_[0]}));
    // Constants without a plain literal, through an op so that they are operands, not outputs.
    const uint32_t floats[] = {0x7f800000u, 0xff800000u, 0x7fc00000u, 0x7fa00001u, 0x80000000u, 0x00000001u,
                               0x007fffffu, 0x7f7fffffu, 0x3dcccccdu, 0x4b800001u, 0xc2f6e979u};
    for (uint32_t bits : floats) out(mk(Op::Add, Type::F32, {b_.constant_f32(std::bit_cast<float>(bits)), f_[3]}));
    for (int32_t v : {std::numeric_limits<int32_t>::min(), std::numeric_limits<int32_t>::max(), -1, 0})
      out(mk(Op::Add, Type::I32, {b_.constant_i32(v), i_[0]}));
    out(mk(Op::Add, Type::U32, {b_.constant_u32(0xffffffffu), u_[1]}));
    out(b_.constant_f32(-0.0f));
    // Lookups: filtered at level 0 and at a computed level, and fetched at converted ints,
    // at a float that stands for an int, and at a constant.
    p_.textures_used = {0, 2};
    const NodeId level = mk(Op::Floor, Type::F32, {f_[2]});
    out(mk(Op::Texture, Type::F32, {f_[0], f_[1], b_.constant_f32(0.0f)}, 0 * 4 + 1));
    out(mk(Op::Texture, Type::F32, {f_[0], f_[3], level}, 2 * 4 + 3));
    const NodeId fx = mk(Op::Convert, Type::F32, {i_[0]}), fy = mk(Op::Floor, Type::F32, {f_[3]});
    out(mk(Op::Texture, Type::F32, {fx, fy, b_.constant_f32(2.0f)}, 2 * 4 + 0 + kTexelFetch));
    return std::move(p_);
  }

 private:
  Graph& g() { return p_.graph; }
  NodeId mk(Op op, Type t, std::initializer_list<NodeId> args, uint32_t imm = 0) { return b_.make(op, t, args, imm); }
  NodeId in(const std::string& name, int component, Type t, InputKind kind = InputKind::Uniform) {
    p_.inputs.push_back({name, component, kind, t});
    return b_.input(uint32_t(p_.inputs.size() - 1), t);
  }
  // One more output, r<n>, carrying the node's bits.
  void out(NodeId id) {
    const Type t = g()[id].type;
    const NodeId f = t == Type::F32    ? id
                     : t == Type::Bool ? mk(Op::Convert, Type::F32, {id})
                                       : mk(Op::Bitcast, Type::F32, {id});
    p_.outputs.push_back({"r" + std::to_string(p_.outputs.size()), {f}, {}});
  }

  Program p_;
  GraphBuilder b_;
  std::vector<NodeId> f_, i_, u_, b2_;
};

// Operand values that reach the corners of every op: signed zeros, NaN, infinities,
// denormals, INT_MIN, shift counts past 31, and plain ones.
std::vector<std::vector<Value>> corner_inputs(const Program& p) {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const float times[] = {1.7f, -0.0f, nan, inf, -2.5f, 3.4e38f, 1e-40f, 0.5f};
  const float mouse_x[] = {-3.25f, 7.0f, 0.0f, -inf, 2.5f, -1.5f, 4e9f, 1.0f};
  const float mouse_y[] = {0.75f, -7.0f, 1e-45f, 65.0f, -0.0f, 2.0f, -4e9f, 3.0f};
  const float frag[] = {10.5f, 311.25f, 0.5f, 959.5f, 4.75f, -1.0f, 100.0f, 33.0f};
  const int32_t frames[] = {0, -7, std::numeric_limits<int32_t>::min(), 123456789, 33, 31, -1, 5};
  std::vector<std::vector<Value>> sets;
  for (size_t k = 0; k < std::size(times); ++k) {
    std::vector<Value> v;
    for (const InputSlot& s : p.inputs) {
      if (s.name == "iTime") v.push_back(Value::f(times[k]));
      else if (s.name == "iMouse") v.push_back(Value::f(s.component == 0 ? mouse_x[k] : mouse_y[k]));
      else if (s.name == "iFrame") v.push_back(Value::i(frames[k]));
      else if (s.name == "fragCoord") v.push_back(Value::f(frag[k]));
      else v.push_back(Value::f(0.0f));
    }
    sets.push_back(v);
  }
  return sets;
}

TEST(GlslEmit, EveryOpAndAwkwardConstantRoundTripsBitExactly) {
  const Program p = EveryOpProgram().build();
  const std::string text = emit_glsl(p);
  for (const char* spelling : {"floatBitsToInt(", "uintBitsToFloat(0x7fa00001u)", "int(0x80000000u)", "roundEven(",
                               "atan(", "texelFetch(iChannel2, ivec2(", "textureLod(iChannel2", "texture(iChannel0",
                               " ^^ ", " >> ", "(-0.0)", "4294967295u"})
    EXPECT_NE(text.find(spelling), std::string::npos) << spelling << " missing from\n" << text;
  const Program again = recompile(text);
  ASSERT_FALSE(again.outputs.empty()) << text;
  const std::vector<std::vector<Value>> a = corner_inputs(p), b = corner_inputs(again);
  expect_same_outputs(p, again, a, b);
}

// What the header says: the real type of a per-pixel input whose components are only partly
// read, the aux outputs, comment lines, and uniforms by their predeclared names.
TEST(GlslEmit, DeclaresInputsOutputsAndHeader) {
  CompileResult r = compile_source("in vec3 hitPosition;\nout vec2 extra;\nout float depth;\n"
                                   "void mainImage(out vec4 c, in vec2 f) {\n"
                                   "  extra = vec2(hitPosition.y, iChannelResolution[2].y);\n"
                                   "  depth = float(iFrame);\n"
                                   "  c = vec4(f.x * iTime, iResolution.y, iMouse.w, 1.0);\n}\n",
                                   "t.glsl");
  ASSERT_TRUE(r.ok()) << r.format_diagnostics();
  const std::string text = emit_glsl(*r.program, {{"first line", "two\nlines"}});
  EXPECT_EQ(text.rfind("// first line\n// two\n// lines\nin vec3 hitPosition;\nout vec2 extra;\nout float depth;\n"
                       "void mainImage(out vec4 fragColor, in vec2 fragCoord) {\n",
                       0),
            0u)
      << text;
  for (const char* use : {"hitPosition.y", "iChannelResolution[2].y", "float(iFrame)", "fragCoord.x * iTime",
                          "iResolution.y", "iMouse.w", "extra = vec2(", "depth = v"})
    EXPECT_NE(text.find(use), std::string::npos) << use << " missing from\n" << text;
  EXPECT_EQ(text.find("hitPosition.x"), std::string::npos) << text;
}

// Without comments every declaration is `T v<id> = ...;`.
TEST(GlslEmit, VariableCommentsCanBeLeftOut) {
  CompileResult r = compile_source("void mainImage(out vec4 c, in vec2 f) { float col = f.x * 2.0; c = vec4(col); }",
                                   "t.glsl");
  ASSERT_TRUE(r.ok());
  GlslEmitOptions options;
  EXPECT_NE(emit_glsl(*r.program, options).find("  // col"), std::string::npos);
  options.variable_comments = false;
  EXPECT_EQ(emit_glsl(*r.program, options).find("//"), std::string::npos);
}

// ---- Refusals ---------------------------------------------------------------------------

// A minimal valid program (fragColor = iTime) to break in one place.
struct Broken {
  Program p;
  GraphBuilder b{p.graph};
  NodeId time;
  Broken() {
    b.fold_constants = false;
    p.inputs.push_back({"iTime", 0, InputKind::Uniform, Type::F32});
    time = b.input(0, Type::F32);
    p.outputs.push_back({"fragColor", {time, time, time, time}, {}});
  }
  void color(NodeId id) { p.outputs[0].components[0] = id; }
  std::string error() {
    try {
      emit_glsl(p);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "no error";
  }
};

TEST(GlslEmit, RefusesWhatGlslCannotSay) {
  {
    Broken k;
    const NodeId t = k.b.constant_bool(true);
    k.color(k.b.make(Op::Convert, Type::F32, {k.b.make(Op::Lt, Type::Bool, {t, t})}));
    EXPECT_EQ(k.error(), "emit_glsl: node 2 (Lt): GLSL has no ordering comparison of bools");
  }
  {
    Broken k;
    k.color(k.b.make(Op::Convert, Type::F32, {k.b.make(Op::Bitcast, Type::Bool, {k.time})}));
    EXPECT_EQ(k.error(), "emit_glsl: node 1 (Bitcast): GLSL has no bitcast between bool and f32");
  }
  {
    Broken k;
    k.p.textures_used = {1};
    const NodeId half = k.b.constant_f32(2.5f);
    k.color(k.b.make(Op::Texture, Type::F32, {half, k.time, k.time}, 4 + kTexelFetch));
    EXPECT_EQ(k.error(), "emit_glsl: node 2 (Texture): texelFetch at 2.5, which is not a whole number in int range");
  }
  {
    Broken k;
    k.p.inputs[0].name = "iDate";
    EXPECT_EQ(k.error(), "emit_glsl: input 'iDate' component 0: the compiler predeclares no uniform of that name");
  }
  {
    Broken k;
    k.p.inputs[0] = {"hitUV", 2, InputKind::PerPixel, Type::F32};
    EXPECT_EQ(k.error(), "emit_glsl: input 'hitUV' component 2: out of range (it has 2)");
  }
  {
    Broken k;
    k.p.outputs.push_back({"v0", {k.time}, {}});
    EXPECT_EQ(k.error(), "emit_glsl: output 'v0': the name of one of the emitter's temporaries (v<id>)");
  }
  {
    Broken k;
    k.p.graph[0].type = Type::I32;  // the slot says f32
    const std::string want = "emit_glsl: the program is not valid: node 0 (Input): type differs from its input slot's";
    EXPECT_EQ(k.error().rfind(want, 0), 0u) << k.error();
  }
  {
    Broken k;
    GlslEmitOptions options;
    options.header_comment = {"ends in \\"};
    EXPECT_THROW(emit_glsl(k.p, options), std::runtime_error);
  }
}

// ---- Mesa -------------------------------------------------------------------------------

// Mesa compiles an emitted shader in time that grows with its length (every loop comes
// unrolled: the conformance shaders of a few thousand nodes take seconds each, where their
// originals take a tenth of one), so only the shorter ones run by default. They cover the
// quad parity, textures, Mesa's fp mode, uint hashing and switch lowering;
// SHADETRACE_GLSL_EMIT_MESA_ALL=1 runs the rest too.
constexpr size_t kMesaNodeLimit = 1000;

class GlslEmitMesa : public testing::TestWithParam<std::string> {};

// Mesa cannot be asked for our interpreter's textures, so a shader that reads images is held
// against Mesa's own render of the original instead, with the images bound.
TEST_P(GlslEmitMesa, EmittedShaderRendersLikeTheOriginal) {
  const std::string shader = GetParam();
  CompileOptions options;
  if (tools::shows_mesa_fp(shader)) options.fp_mode = FpMode::Mesa;
  CompileResult original = compile_file(shader, options);
  ASSERT_TRUE(original.ok()) << original.format_diagnostics();
  if (original.program->graph.size() > kMesaNodeLimit && !std::getenv("SHADETRACE_GLSL_EMIT_MESA_ALL"))
    GTEST_SKIP() << original.program->graph.size() << " nodes, more than " << kMesaNodeLimit
                 << ": slow for Mesa to compile unrolled (SHADETRACE_GLSL_EMIT_MESA_ALL=1 runs it)";
  const fs::path emitted = fs::temp_directory_path() /
      ("shadetrace_glsl_emit_" + std::to_string(getpid()) + "_" + fs::path(shader).filename().string());
  std::ofstream(emitted) << emit_glsl(*original.program, {{"emitted from " + shader}});

  const tools::MesaSampling grid = tools::conformance_sampling(*original.program);
  const std::array<std::string, 4> textures = tools::declared_textures(shader);
  const tools::MesaResult theirs =
      tools::run_mesa_render(tools::mesa_render_binary(), emitted.string(), "llvmpipe", grid, 0, 0, textures);
  if (theirs.status == tools::MesaResult::Status::NoContext) {
    fs::remove(emitted);
    GTEST_SKIP() << "Mesa cannot create an OSMesa GL 3.3 context with llvmpipe here: " << theirs.log;
  }
  ASSERT_EQ(theirs.status, tools::MesaResult::Status::Ok) << "Mesa rejects " << emitted << ":\n" << theirs.log;
  fs::remove(emitted);
  const tools::MesaResult before =
      tools::run_mesa_render(tools::mesa_render_binary(), shader, "llvmpipe", grid, 0, 0, textures);
  ASSERT_EQ(before.status, tools::MesaResult::Status::Ok) << before.log;

  const float tolerance = tools::kConformanceTolerance;
  const bool has_textures = std::any_of(textures.begin(), textures.end(), [](const std::string& t) { return !t.empty(); });
  if (has_textures) {
    const double share = tools::share_within(theirs.rgba.data(), before.rgba.data(), grid.count(), tolerance);
    std::printf("[glsl_emit] %-28s llvmpipe, emitted against original: %.4f\n", fs::path(shader).filename().c_str(), share);
    EXPECT_GE(share, tools::kConformanceBarWithoutSineHash);
    return;
  }
  std::string unknown;
  const std::vector<float> ours = tools::interpret_grid(*original.program, grid, &unknown);
  ASSERT_TRUE(unknown.empty()) << "input '" << unknown << "' has no value in this test";
  const double emitted_share = tools::share_within(ours.data(), theirs.rgba.data(), grid.count(), tolerance);
  const double original_share = tools::share_within(ours.data(), before.rgba.data(), grid.count(), tolerance);
  std::printf("[glsl_emit] %-28s within 2e-3 of our original: llvmpipe emitted %.4f, original %.4f\n",
              fs::path(shader).filename().c_str(), emitted_share, original_share);
  EXPECT_GE(emitted_share, std::min(original_share, tools::kConformanceBarWithoutSineHash)) << shader;
}

// Mesa accepts every spelling the emitter uses (uint negation, ^^, the bitcasts, texelFetch,
// the constants): the every-op program's aux outputs are plain globals to Mesa, but each
// statement is still type-checked.
TEST(GlslEmit, EveryOpShaderCompilesInMesa) {
  const fs::path emitted = fs::temp_directory_path() / ("shadetrace_glsl_emit_" + std::to_string(getpid()) + "_ops.glsl");
  std::ofstream(emitted) << emit_glsl(EveryOpProgram().build());
  tools::MesaSampling one;
  one.columns = one.rows = 1;
  const tools::MesaResult r = tools::run_mesa_render(tools::mesa_render_binary(), emitted.string(), "llvmpipe", one);
  fs::remove(emitted);
  if (r.status == tools::MesaResult::Status::NoContext) GTEST_SKIP() << "no Mesa context: " << r.log;
  EXPECT_EQ(r.status, tools::MesaResult::Status::Ok) << r.log;
}

std::string stem(const testing::TestParamInfo<std::string>& info) { return fs::path(info.param).stem().string(); }

INSTANTIATE_TEST_SUITE_P(glsl_emit, GlslEmitMesa, testing::ValuesIn(tools::conformance_shaders()), stem);

}  // namespace
}  // namespace st
