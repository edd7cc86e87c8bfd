// The scalar SSA graph: the contract between the compiler and every layer after it.
//
// Every node yields one value per pixel, of type f32, i32, u32 or bool. Vectors,
// matrices, structs and arrays are scalarised at lowering; loops are unrolled and
// branches if-converted, so a graph is straight-line code. Nodes live in one array in
// program order (operands always precede their users); a NodeId is an index into it.
//
// Semantics of every op are defined once, in scalar form, by `eval_op` in
// compiler/scalar_ops.h; the reference interpreter and constant folding use it, and the
// runtime's vectorised kernels must agree with it (bit-exact except for documented
// approximations of transcendental functions).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace st {

using NodeId = uint32_t;
inline constexpr NodeId kNoNode = 0xffffffffu;

enum class Type : uint8_t { F32, I32, U32, Bool };
std::string_view type_name(Type t);

// X-macro: name, arity. Operand types and result types are stated per group.
//
//   Leaves
//     Const      imm = the value's 32 bits (float bits for f32, 0/1 for bool)
//     Input      imm = index into Program::inputs (a per-pixel input or a uniform component)
//   Arithmetic (operands and result of the node's type; f32, i32 or u32)
//     Add Sub Mul Div Neg Mod Min Max Abs Sign
//       Div on integers truncates; x/0 on integers yields 0 (GLSL: undefined).
//       Mod on f32 is GLSL mod: x - y*floor(x/y), evaluated in f32 step by step.
//       Mod on integers is C++ %, x%0 yields 0.
//   Float-only (f32 -> f32)
//     Floor Ceil Trunc Round RoundEven Fract Sqrt InverseSqrt Exp Exp2 Log Log2 Pow
//     Sin Cos Tan Asin Acos Atan Atan2 Sinh Cosh Tanh Asinh Acosh Atanh
//       Round rounds half away from zero (GLSL leaves it open; C's roundf).
//       Fract is x - floor(x). Atan2 is atan(y, x) with operands (y, x).
//   Integer-only (i32 or u32)
//     BitAnd BitOr BitXor BitNot Shl Shr   (shift count taken modulo 32; Shr is
//       arithmetic on i32, logical on u32)
//   Comparisons (operands of one type, result bool)
//     Lt Le Gt Ge Eq Ne
//   Logic (bool)
//     And Or Xor Not
//   Select      (cond: bool, a, b) -> a where cond else b; a, b and result share a type
//   Conversions (result is the node's type)
//     Convert   value conversion: f32->int truncates toward zero (out of range: 0),
//               int->f32 rounds to nearest, bool->number 0/1, number->bool (x != 0)
//     Bitcast   reinterpret the 32 bits (floatBitsToInt, intBitsToFloat, ...)
//   Predicates (f32 -> bool)
//     IsNan IsInf
//   Texture     (u, v, lod: f32) -> f32; imm = channel * 4 + component. The runtime samples
//               iChannel<channel> (bilinear, repeat wrap) and returns one component. With
//               kTexelFetch added to imm (texelFetch) u, v and lod are whole numbers: the
//               texel (u, v) of level lod, exactly, and 0 outside the level or the chain.
#define ST_FOR_EACH_OP(X)                                                                   \
  X(Const, 0) X(Input, 0)                                                                   \
  X(Add, 2) X(Sub, 2) X(Mul, 2) X(Div, 2) X(Neg, 1) X(Mod, 2) X(Min, 2) X(Max, 2)           \
  X(Abs, 1) X(Sign, 1)                                                                      \
  X(Floor, 1) X(Ceil, 1) X(Trunc, 1) X(Round, 1) X(RoundEven, 1) X(Fract, 1)                \
  X(Sqrt, 1) X(InverseSqrt, 1) X(Exp, 1) X(Exp2, 1) X(Log, 1) X(Log2, 1) X(Pow, 2)          \
  X(Sin, 1) X(Cos, 1) X(Tan, 1) X(Asin, 1) X(Acos, 1) X(Atan, 1) X(Atan2, 2)                \
  X(Sinh, 1) X(Cosh, 1) X(Tanh, 1) X(Asinh, 1) X(Acosh, 1) X(Atanh, 1)                      \
  X(BitAnd, 2) X(BitOr, 2) X(BitXor, 2) X(BitNot, 1) X(Shl, 2) X(Shr, 2)                    \
  X(Lt, 2) X(Le, 2) X(Gt, 2) X(Ge, 2) X(Eq, 2) X(Ne, 2)                                     \
  X(And, 2) X(Or, 2) X(Xor, 2) X(Not, 1)                                                    \
  X(Select, 3)                                                                              \
  X(Convert, 1) X(Bitcast, 1)                                                               \
  X(IsNan, 1) X(IsInf, 1)                                                                   \
  X(Texture, 3)

enum class Op : uint8_t {
#define ST_OP_ENUM(name, arity) name,
  ST_FOR_EACH_OP(ST_OP_ENUM)
#undef ST_OP_ENUM
};

// Op::Texture's immediate: channel * 4 + component, plus kTexelFetch for texelFetch.
inline constexpr uint32_t kTexelFetch = 16;
inline int texture_channel(uint32_t imm) { return int(imm & 15) / 4; }
inline int texture_component(uint32_t imm) { return int(imm & 3); }
inline bool texture_fetches(uint32_t imm) { return (imm & kTexelFetch) != 0; }

#define ST_OP_COUNT(name, arity) +1
inline constexpr int kOpCount = 0 ST_FOR_EACH_OP(ST_OP_COUNT);
#undef ST_OP_COUNT

std::string_view op_name(Op op);
int op_arity(Op op);

// A source position: file index into Graph::files, 1-based line and column (0 = unknown).
struct SourceLoc {
  uint32_t file = 0;
  uint32_t line = 0;
  uint32_t col = 0;
};

// Where a node sits in the unrolled loop nest: the innermost loop (index into
// Program::loops, -1 outside any loop) and the iteration of that loop (0-based).
struct LoopContext {
  int32_t loop = -1;
  int32_t iteration = 0;
};

struct Node {
  Op op = Op::Const;
  Type type = Type::F32;
  uint8_t num_args = 0;
  std::array<NodeId, 3> args{kNoNode, kNoNode, kNoNode};
  uint32_t imm = 0;       // see the op table above
  SourceLoc loc;          // where the value was computed in the source
  uint32_t name = 0;      // index into Graph::strings: source variable with component,
                          // e.g. "col.x"; 0 = the empty string (anonymous temporary)
  LoopContext loop;
  int32_t blackbox = -1;  // index into Program::blackbox_calls when computed inside a
                          // black-box call (a built-in helper or a pragma'd function)
  NodeId guard = kNoNode; // bool node: the value is only needed where guard is true
                          // (if-branch taken, loop still running); kNoNode = always.
                          // Used by branch/loop emulation; merged nodes lose their guard.

  NodeId arg(int i) const { return args[static_cast<size_t>(i)]; }
};

struct Graph {
  std::vector<Node> nodes;
  std::vector<std::string> strings{""};  // interned names; strings[0] is ""
  std::vector<std::string> files;        // source file names, by SourceLoc::file

  const Node& operator[](NodeId id) const { return nodes[id]; }
  Node& operator[](NodeId id) { return nodes[id]; }
  size_t size() const { return nodes.size(); }
  const std::string& name_of(NodeId id) const { return strings[nodes[id].name]; }
  uint32_t intern(std::string_view s);
};

// How a per-pixel value reaches the shader.
enum class InputKind : uint8_t {
  Uniform,     // the same for every pixel of a frame: iTime, iResolution, iMouse, ...
  FragCoord,   // mainImage's fragCoord (jittered sample position in pixels)
  PerPixel,    // a renderer-provided `in` global (rayDir, hitMask, ... see docs/ARCHITECTURE.md §3)
  QuadParity,  // "quadParity": the pixel's column (component 0) and row (1) in its 2x2 quad,
               // 0 or 1: fragCoord's pixel index & 1 (x from the left, y from the bottom, as
               // fragCoord counts). What dFdx, dFdy and fwidth read (compiler/LANGUAGE.md).
};

// One scalar input slot, e.g. "rayDir.y" (name "rayDir", component 1).
struct InputSlot {
  std::string name;  // GLSL name without component
  int component = 0;
  InputKind kind = InputKind::PerPixel;
  Type type = Type::F32;
};

// A named output: fragColor (4 components) and every global `out` (normal, depth, ...).
struct Output {
  std::string name;
  std::vector<NodeId> components;
  SourceLoc loc;
};

enum class LoopClassOverride : uint8_t { Auto, Iterative, Plain };

// A loop-carried variable component: its value before the loop and after each iteration.
struct CarriedValue {
  std::string name;                // e.g. "t" or "p.x"
  NodeId before = kNoNode;         // value entering the loop
  std::vector<NodeId> after;       // after[i] = value at the end of iteration i
  bool used_after_loop = false;    // read after the loop ends (an output variable)
};

// One unrolled loop instance (each inlined call site of a loop is its own loop).
struct LoopInfo {
  SourceLoc loc;
  int32_t parent = -1;             // enclosing loop, -1 if none
  int32_t parent_iteration = 0;
  int iterations = 0;              // unrolled count
  LoopClassOverride override_class = LoopClassOverride::Auto;
  std::vector<NodeId> active;      // active[i]: bool, pixel still in the loop at iteration i
                                   // (kNoNode = always); break/return masks folded in
  std::vector<CarriedValue> carried;
  // The class the loop-class pass gave the loop (Auto = not classified yet); the trace
  // manifest reads it. Additive field owned by the trace passes.
  LoopClassOverride trace_class = LoopClassOverride::Auto;
};

// One inlined call of a black-box function (built-in helper or `#pragma shadetrace blackbox`).
struct BlackBoxCall {
  std::string function;
  SourceLoc loc;
  std::vector<NodeId> returns;     // the scalar components of the returned value
};

// Everything the later layers consume.
struct Program {
  Graph graph;
  std::vector<InputSlot> inputs;   // Op::Input imm indexes this
  std::vector<Output> outputs;     // outputs[0] is fragColor
  std::vector<LoopInfo> loops;
  std::vector<BlackBoxCall> blackbox_calls;
  std::vector<NodeId> trace;       // trace nodes in trace order (set by the trace passes;
                                   // lowering fills it with every candidate)
  std::vector<int> textures_used;  // iChannel indices sampled
  // Values stored into `precise` variables. Under FpMode::Mesa they and everything they are
  // computed from keep strict semantics (compiler/fp_mesa.h); nothing else reads them.
  std::vector<NodeId> precise_values;
  size_t builder_merged = 0;       // GraphBuilder::merged_count() at the end of lowering
                                   // (the duplicates pass reports it)

  const Output* find_output(std::string_view name) const;
  int find_input(std::string_view name, int component) const;  // -1 if absent
};

// Calls f(NodeId&) on every node id a Program holds outside its graph: output components,
// loop masks and carried values, black-box returns, precise values and the trace. For the
// passes that rebuild the graph under new numbers.
template <typename F>
void for_each_held_id(Program& p, F&& f) {
  for (Output& o : p.outputs)
    for (NodeId& c : o.components) f(c);
  for (LoopInfo& l : p.loops) {
    for (NodeId& a : l.active) f(a);
    for (CarriedValue& cv : l.carried) {
      f(cv.before);
      for (NodeId& a : cv.after) f(a);
    }
  }
  for (BlackBoxCall& b : p.blackbox_calls)
    for (NodeId& r : b.returns) f(r);
  for (NodeId& v : p.precise_values) f(v);
  for (NodeId& t : p.trace) f(t);
}

// Hash-consing graph builder: an identical (op, type, args, imm) node is never created
// twice; the first creation's location, name and loop context are kept.
class GraphBuilder {
 public:
  explicit GraphBuilder(Graph& graph);
  NodeId constant_f32(float v);
  NodeId constant_i32(int32_t v);
  NodeId constant_u32(uint32_t v);
  NodeId constant_bool(bool v);
  NodeId input(uint32_t slot, Type type);
  // Creates (or finds) a node. When every operand is constant (and the op is not
  // Texture) the result is folded through eval_op into a Const.
  NodeId make(Op op, Type type, std::initializer_list<NodeId> args, uint32_t imm = 0);

  // Attributes given to nodes created from now on.
  SourceLoc loc;
  std::string name;
  LoopContext loop;
  int32_t blackbox = -1;
  NodeId guard = kNoNode;
  bool fold_constants = true;

  size_t merged_count() const { return merged_; }  // creations answered by an existing node

 private:
  NodeId add(Node n);
  Graph& g_;
  struct Key {
    Op op; Type type; uint32_t imm; std::array<NodeId, 3> args;
    bool operator==(const Key&) const = default;
  };
  struct KeyHash { size_t operator()(const Key& k) const; };
  std::unordered_map<Key, NodeId, KeyHash> table_;
  size_t merged_ = 0;
};

}  // namespace st
