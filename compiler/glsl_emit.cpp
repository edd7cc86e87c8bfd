#include "compiler/glsl_emit.h"

#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string_view>
#include <unordered_set>

#include "compiler/shader_inputs.h"
#include "compiler/validate.h"

namespace st {
namespace {

[[noreturn]] void refuse(const std::string& why) { throw std::runtime_error("emit_glsl: " + why); }

constexpr const char* kSwizzle = "xyzw";

const char* glsl_type(Type t) {
  switch (t) {
    case Type::F32: return "float";
    case Type::I32: return "int";
    case Type::U32: return "uint";
    case Type::Bool: return "bool";
  }
  return "?";
}

const char* float_vector_type(size_t components) {
  static constexpr const char* kNames[] = {"float", "vec2", "vec3", "vec4"};
  return kNames[components - 1];
}

// The uniforms the compiler predeclares (Lowerer::declare_builtin_uniforms), by the name an
// InputSlot carries; iChannelResolution's elements carry "iChannelResolution[N]".
struct Uniform {
  std::string_view name;
  int components;
  Type type;
};
constexpr Uniform kUniforms[] = {{"iResolution", 3, Type::F32}, {"iTime", 1, Type::F32},
                                 {"iTimeDelta", 1, Type::F32},  {"iFrame", 1, Type::I32},
                                 {"iMouse", 4, Type::F32}};
constexpr Uniform kChannelResolution = {"iChannelResolution[N]", 3, Type::F32};

const Uniform* find_uniform(std::string_view name) {
  for (const Uniform& u : kUniforms)
    if (u.name == name) return &u;
  if (name.size() == 21 && name.substr(0, 19) == "iChannelResolution[" && name[19] >= '0' && name[19] <= '3' &&
      name[20] == ']')
    return &kChannelResolution;
  return nullptr;
}

// The shortest decimal that reads back as exactly these bits (std::to_chars guarantees it for
// a correctly rounding reader; the parser reads with strtof, which is one). Negative values
// are parenthesised so that any operator may precede them; non-finite ones have no literal.
std::string float_literal(uint32_t bits) {
  const float f = std::bit_cast<float>(bits);
  if (!std::isfinite(f)) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "uintBitsToFloat(0x%08xu)", unsigned(bits));
    return buf;
  }
  if (std::signbit(f)) return "(-" + float_literal(bits & 0x7fffffffu) + ")";
  char buf[48];
  const auto end = std::to_chars(buf, buf + sizeof buf, f).ptr;
  std::string s(buf, end);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

// INT_MIN has no literal: 2147483648 does not fit an int.
std::string int_literal(int32_t v) {
  if (v == INT32_MIN) return "int(0x80000000u)";
  if (v < 0) return "(-" + std::to_string(-int64_t(v)) + ")";
  return std::to_string(v);
}

bool is_identifier(std::string_view s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  return true;
}

// v<digits>: the emitter's temporaries.
bool is_temporary_name(std::string_view s) {
  if (s.size() < 2 || s[0] != 'v') return false;
  for (char c : s.substr(1))
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  return true;
}

// Only names the front end makes ("col.x", "a[2].y") go into comments: anything else could
// end the comment or the line.
bool is_comment_safe(std::string_view s) {
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '[' || c == ']')) return false;
  return true;
}

class Emitter {
 public:
  Emitter(const Program& program, const GlslEmitOptions& options)
      : p_(program), g_(program.graph), options_(options) {}

  std::string run() {
    const std::vector<std::string> problems = validate(p_);
    if (!problems.empty())
      refuse("the program is not valid: " + problems[0] +
             (problems.size() > 1 ? " (and " + std::to_string(problems.size() - 1) + " more)" : ""));
    mark_reachable();
    check_outputs();
    out_.reserve(g_.size() * 32 + 1024);
    header();
    globals();
    out_ += "void mainImage(out vec4 fragColor, in vec2 fragCoord) {\n";
    for (NodeId id = 0; id < g_.size(); ++id)
      if (statement_[id]) statement(id);
    for (const Output& o : p_.outputs) {
      out_ += "  ";
      out_ += o.name;
      out_ += " = ";
      if (o.components.size() > 1) {
        out_ += float_vector_type(o.components.size());
        out_ += '(';
      }
      for (size_t c = 0; c < o.components.size(); ++c) {
        if (c) out_ += ", ";
        operand(o.components[c]);
      }
      if (o.components.size() > 1) out_ += ')';
      out_ += ";\n";
    }
    out_ += "}\n";
    return std::move(out_);
  }

 private:
  std::string at(NodeId id) const { return "node " + std::to_string(id) + " (" + std::string(op_name(g_[id].op)) + ")"; }

  // What the outputs read, and of that what becomes a statement: every op but the leaves
  // written in place (constants, and inputs other than the quad parity, which is computed).
  void mark_reachable() {
    std::vector<char> reachable(g_.size(), 0);
    for (const Output& o : p_.outputs)
      for (NodeId c : o.components) reachable[c] = 1;
    for (NodeId id = NodeId(g_.size()); id-- > 0;) {
      if (!reachable[id]) continue;
      const Node& n = g_[id];
      for (int i = 0; i < n.num_args; ++i) reachable[n.arg(i)] = 1;
    }
    statement_.assign(g_.size(), 0);
    leaf_.resize(g_.size());
    for (NodeId id = 0; id < g_.size(); ++id) {
      if (!reachable[id]) continue;
      const Node& n = g_[id];
      if (n.op == Op::Input) check_input(id);
      if (n.op == Op::Const) leaf_[id] = constant(n);
      else if (n.op == Op::Input && p_.inputs[n.imm].kind != InputKind::QuadParity) leaf_[id] = input(id);
      else statement_[id] = 1;
    }
  }

  std::string constant(const Node& n) const {
    switch (n.type) {
      case Type::F32: return float_literal(n.imm);
      case Type::I32: return int_literal(int32_t(n.imm));
      case Type::U32: return std::to_string(n.imm) + "u";
      case Type::Bool: return n.imm ? "true" : "false";
    }
    return "?";
  }

  // An input read where it is used, as the compiler names it.
  std::string input(NodeId id) const {
    const InputSlot& s = p_.inputs[g_[id].imm];
    const std::string component = std::string(".") + kSwizzle[s.component];
    switch (s.kind) {
      case InputKind::FragCoord: return "fragCoord" + component;
      case InputKind::Uniform: return find_uniform(s.name)->components == 1 ? s.name : s.name + component;
      case InputKind::PerPixel:
        return find_per_pixel_input(s.name)->components == 1 ? s.name : s.name + component;
      case InputKind::QuadParity: break;
    }
    return "?";
  }

  void check_input(NodeId id) {
    const InputSlot& s = p_.inputs[g_[id].imm];
    const std::string slot = "input '" + s.name + "' component " + std::to_string(s.component);
    int components = 2;
    Type type = Type::F32;
    switch (s.kind) {
      case InputKind::FragCoord:
      case InputKind::QuadParity:
        break;
      case InputKind::Uniform: {
        const Uniform* u = find_uniform(s.name);
        if (!u) refuse(slot + ": the compiler predeclares no uniform of that name");
        components = u->components;
        type = u->type;
        break;
      }
      case InputKind::PerPixel: {
        const PerPixelInput* known = find_per_pixel_input(s.name);
        if (!known)
          refuse(slot + ": the renderer provides no per-pixel input of that name (" + per_pixel_input_names() + ")");
        components = known->components;
        per_pixel_used_.insert(s.name);
        break;
      }
    }
    if (s.component < 0 || s.component >= components)
      refuse(slot + ": out of range (it has " + std::to_string(components) + ")");
    if (s.type != type)
      refuse(slot + ": has type " + std::string(type_name(s.type)) + ", the compiler gives it " +
             std::string(type_name(type)));
  }

  void check_outputs() {
    std::unordered_set<std::string> names = {"fragCoord", "mainImage", "main"};
    for (const PerPixelInput& in : kPerPixelInputs) names.insert(in.name);
    for (const Uniform& u : kUniforms) names.insert(std::string(u.name));
    names.insert("iChannelResolution");
    for (size_t o = 0; o < p_.outputs.size(); ++o) {
      const Output& out = p_.outputs[o];
      const std::string what = "output '" + out.name + "'";
      if (o > 0) {
        if (!is_identifier(out.name) || out.name.rfind("gl_", 0) == 0) refuse(what + ": not a GLSL identifier");
        if (is_temporary_name(out.name)) refuse(what + ": the name of one of the emitter's temporaries (v<id>)");
        if (out.components.empty() || out.components.size() > 4) refuse(what + ": needs 1 to 4 components");
      }
      if (!names.insert(out.name).second) refuse(what + ": the name is taken");
      for (NodeId c : out.components)
        if (g_[c].type != Type::F32)
          refuse(what + ": a component is " + at(c) + " of type " + std::string(type_name(g_[c].type)));
    }
  }

  void header() {
    for (const std::string& text : options_.header_comment) {
      size_t start = 0;
      while (start <= text.size()) {
        size_t end = text.find('\n', start);
        if (end == std::string::npos) end = text.size();
        std::string_view line(text.data() + start, end - start);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        if (!line.empty() && line.back() == '\\')
          refuse("a header comment line ends in a backslash, which would continue the comment into the next line");
        out_ += "//";
        if (!line.empty()) out_ += ' ';
        out_ += line;
        out_ += '\n';
        start = end + 1;
      }
    }
  }

  void globals() {
    // Declared whole, with the renderer's type, whichever components are still read.
    for (const PerPixelInput& in : kPerPixelInputs) {
      if (!per_pixel_used_.count(in.name)) continue;
      out_ += "in ";
      out_ += float_vector_type(size_t(in.components));
      out_ += ' ';
      out_ += in.name;
      out_ += ";\n";
    }
    for (size_t o = 1; o < p_.outputs.size(); ++o) {
      out_ += "out ";
      out_ += float_vector_type(p_.outputs[o].components.size());
      out_ += ' ';
      out_ += p_.outputs[o].name;
      out_ += ";\n";
    }
  }

  void operand(NodeId id) {
    if (statement_[id]) {
      out_ += 'v';
      out_ += std::to_string(id);
    } else {
      out_ += leaf_[id];
    }
  }

  // texelFetch takes ints where the graph holds their float conversions (Lowerer::texel_fetch):
  // the int itself where it is still there, otherwise the float converted back, which is the
  // same number as long as it is a whole one in int range (what the op requires).
  void int_operand(NodeId texture, NodeId id) {
    const Node& n = g_[id];
    if (n.op == Op::Convert && g_[n.arg(0)].type == Type::I32) {
      operand(n.arg(0));
      return;
    }
    if (n.op == Op::Const) {
      const float f = std::bit_cast<float>(n.imm);
      if (!(f == std::trunc(f) && std::fabs(f) < 2147483648.0f))
        refuse(at(texture) + ": texelFetch at " + float_literal(n.imm) + ", which is not a whole number in int range");
      out_ += int_literal(int32_t(f));
      return;
    }
    out_ += "int(";
    operand(id);
    out_ += ')';
  }

  void call(const char* name, const Node& n) {
    out_ += name;
    out_ += '(';
    for (int i = 0; i < n.num_args; ++i) {
      if (i) out_ += ", ";
      operand(n.arg(i));
    }
    out_ += ')';
  }

  void binary(const Node& n, const char* op) {
    operand(n.arg(0));
    out_ += op;
    operand(n.arg(1));
  }

  void prefix(const Node& n, const char* op) {
    out_ += op;
    operand(n.arg(0));
  }

  void statement(NodeId id) {
    const Node& n = g_[id];
    out_ += "  ";
    out_ += glsl_type(n.type);
    out_ += " v";
    out_ += std::to_string(id);
    out_ += " = ";
    expression(id);
    out_ += ';';
    const std::string& name = g_.name_of(id);
    if (options_.variable_comments && !name.empty() && is_comment_safe(name)) {
      out_ += "  // ";
      out_ += name;
    }
    out_ += '\n';
  }

  // The GLSL that lowers to exactly this node (compiler/lower_expr.cpp, lower_builtins.cpp).
  void expression(NodeId id) {
    const Node& n = g_[id];
    const Type arg = n.num_args > 0 ? g_[n.arg(0)].type : n.type;
    switch (n.op) {
      case Op::Input:  // the quad parity: the pixel index's lowest bit (compiler/LANGUAGE.md)
        out_ += "float(int(floor(fragCoord.";
        out_ += kSwizzle[p_.inputs[n.imm].component];
        out_ += ")) & 1)";
        return;
      case Op::Add: return binary(n, " + ");
      case Op::Sub: return binary(n, " - ");
      case Op::Mul: return binary(n, " * ");
      case Op::Div: return binary(n, " / ");
      case Op::Neg: return prefix(n, "-");
      case Op::Mod: return n.type == Type::F32 ? call("mod", n) : binary(n, " % ");
      case Op::Min: return call("min", n);
      case Op::Max: return call("max", n);
      // GLSL has no abs or sign of a uint: |x| is x, sign(x) is x != 0.
      case Op::Abs:
        if (n.type == Type::U32) return operand(n.arg(0));
        return call("abs", n);
      case Op::Sign:
        if (n.type == Type::U32) {
          out_ += "uint(";
          operand(n.arg(0));
          out_ += " != 0u)";
          return;
        }
        return call("sign", n);
      case Op::Floor: return call("floor", n);
      case Op::Ceil: return call("ceil", n);
      case Op::Trunc: return call("trunc", n);
      case Op::Round: return call("round", n);
      case Op::RoundEven: return call("roundEven", n);
      case Op::Fract: return call("fract", n);
      case Op::Sqrt: return call("sqrt", n);
      case Op::InverseSqrt: return call("inversesqrt", n);
      case Op::Exp: return call("exp", n);
      case Op::Exp2: return call("exp2", n);
      case Op::Log: return call("log", n);
      case Op::Log2: return call("log2", n);
      case Op::Pow: return call("pow", n);
      case Op::Sin: return call("sin", n);
      case Op::Cos: return call("cos", n);
      case Op::Tan: return call("tan", n);
      case Op::Asin: return call("asin", n);
      case Op::Acos: return call("acos", n);
      case Op::Atan: return call("atan", n);
      case Op::Atan2: return call("atan", n);
      case Op::Sinh: return call("sinh", n);
      case Op::Cosh: return call("cosh", n);
      case Op::Tanh: return call("tanh", n);
      case Op::Asinh: return call("asinh", n);
      case Op::Acosh: return call("acosh", n);
      case Op::Atanh: return call("atanh", n);
      case Op::BitAnd: return binary(n, " & ");
      case Op::BitOr: return binary(n, " | ");
      case Op::BitXor: return binary(n, " ^ ");
      case Op::BitNot: return prefix(n, "~");
      case Op::Shl: return binary(n, " << ");
      case Op::Shr: return binary(n, " >> ");
      case Op::Lt:
      case Op::Le:
      case Op::Gt:
      case Op::Ge:
        if (arg == Type::Bool) refuse(at(id) + ": GLSL has no ordering comparison of bools");
        return binary(n, n.op == Op::Lt ? " < " : n.op == Op::Le ? " <= " : n.op == Op::Gt ? " > " : " >= ");
      case Op::Eq: return binary(n, " == ");
      case Op::Ne: return binary(n, " != ");
      case Op::And: return binary(n, " && ");
      case Op::Or: return binary(n, " || ");
      case Op::Xor: return binary(n, " ^^ ");
      case Op::Not: return prefix(n, "!");
      case Op::Select:
        operand(n.arg(0));
        out_ += " ? ";
        operand(n.arg(1));
        out_ += " : ";
        operand(n.arg(2));
        return;
      case Op::Convert: return call(glsl_type(n.type), n);
      case Op::Bitcast:
        if (n.type == Type::Bool || arg == Type::Bool)
          refuse(at(id) + ": GLSL has no bitcast between bool and " +
                 std::string(type_name(n.type == Type::Bool ? arg : n.type)));
        if (n.type == arg) return operand(n.arg(0));
        if (arg == Type::F32) return call(n.type == Type::I32 ? "floatBitsToInt" : "floatBitsToUint", n);
        if (n.type == Type::F32) return call(arg == Type::I32 ? "intBitsToFloat" : "uintBitsToFloat", n);
        return call(glsl_type(n.type), n);  // int <-> uint conversions keep the bits
      case Op::IsNan: return call("isnan", n);
      case Op::IsInf: return call("isinf", n);
      case Op::Texture: return texture(id);
      case Op::Const:
        break;
    }
    refuse(at(id) + ": no GLSL form");
  }

  // One component of a lookup. texture() and textureLod() lower alike (Lowerer::texture_call:
  // the level is the bias of texture's, level 0 plus the bias); texture() is written where
  // the level is 0, as the source most likely said, so that Mesa, which picks texture()'s
  // level from derivatives, samples what the original asked for.
  void texture(NodeId id) {
    const Node& n = g_[id];
    const std::string sampler = "iChannel" + std::to_string(texture_channel(n.imm));
    if (texture_fetches(n.imm)) {
      out_ += "texelFetch(" + sampler + ", ivec2(";
      int_operand(id, n.arg(0));
      out_ += ", ";
      int_operand(id, n.arg(1));
      out_ += "), ";
      int_operand(id, n.arg(2));
      out_ += ')';
    } else {
      const Node& level = g_[n.arg(2)];
      const bool level_zero = level.op == Op::Const && level.imm == 0;
      out_ += level_zero ? "texture(" : "textureLod(";
      out_ += sampler + ", vec2(";
      operand(n.arg(0));
      out_ += ", ";
      operand(n.arg(1));
      out_ += ')';
      if (!level_zero) {
        out_ += ", ";
        operand(n.arg(2));
      }
      out_ += ')';
    }
    out_ += '.';
    out_ += kSwizzle[texture_component(n.imm)];
  }

  const Program& p_;
  const Graph& g_;
  const GlslEmitOptions& options_;
  std::vector<char> statement_;     // by node: written as a declaration of its own
  std::vector<std::string> leaf_;   // by node: the text of a leaf written where it is used
  std::unordered_set<std::string> per_pixel_used_;
  std::string out_;
};

}  // namespace

std::string emit_glsl(const Program& program, const GlslEmitOptions& options) {
  return Emitter(program, options).run();
}

}  // namespace st
