// The executor against the scalar reference interpreter on random graphs (every op and
// type, NaN/Inf/denormal inputs), thread-count and chunk-size independence, and
// guard-based skipping (identical results, and work really skipped).
#include "runtime/executor.h"
#include "runtime/whitening.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <random>
#include <vector>

#include "compiler/compile.h"
#include "compiler/interpreter.h"
#include "compiler/scalar_ops.h"
#include "runtime/exec_plan.h"
#include "runtime/vmath.h"

namespace st {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

int64_t ulp_distance(float a, float b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b) ? 0 : INT64_MAX;
  if (a == 0 && b == 0) return std::signbit(a) == std::signbit(b) ? 0 : 1;
  auto ordered = [](float v) {
    int64_t i = std::bit_cast<int32_t>(v);
    return i < 0 ? int64_t(INT32_MIN) - i : i;
  };
  int64_t d = ordered(a) - ordered(b);
  return d < 0 ? -d : d;
}

// A deterministic texture: a function of (channel, component, u, v, lod) that counts
// the lanes it is asked for.
class FormulaSampler : public TextureSampler {
 public:
  static float at(int channel, int component, float u, float v, float lod, bool fetch = false) {
    return float(channel) + 0.25f * float(component) + u * 0.5f - v * 0.125f + lod + (fetch ? 100.0f : 0.0f);
  }
  void sample(int channel, int component, const float* u, const float* v, const float* lod, size_t n,
              float* out) const override {
    lanes_ += n;
    for (size_t i = 0; i < n; ++i) out[i] = at(channel, component, u[i], v[i], lod[i]);
  }
  void fetch(int channel, int component, const float* x, const float* y, const float* level, size_t n,
             float* out) const override {
    lanes_ += n;
    for (size_t i = 0; i < n; ++i) out[i] = at(channel, component, x[i], y[i], level[i], true);
  }
  size_t lanes() const { return lanes_; }

 private:
  mutable std::atomic<size_t> lanes_{0};
};

const Op kFloatBinary[] = {Op::Add, Op::Sub, Op::Mul, Op::Div, Op::Mod, Op::Min, Op::Max, Op::Pow, Op::Atan2};
const Op kFloatUnary[] = {Op::Neg,  Op::Abs,  Op::Sign, Op::Floor, Op::Ceil, Op::Trunc, Op::Round,
                          Op::RoundEven, Op::Fract, Op::Sqrt, Op::InverseSqrt, Op::Exp, Op::Exp2, Op::Log,
                          Op::Log2, Op::Sin, Op::Cos, Op::Tan, Op::Asin, Op::Acos, Op::Atan, Op::Sinh,
                          Op::Cosh, Op::Tanh, Op::Asinh, Op::Acosh, Op::Atanh};
const Op kIntBinary[] = {Op::Add, Op::Sub, Op::Mul, Op::Div, Op::Mod, Op::Min, Op::Max,
                         Op::BitAnd, Op::BitOr, Op::BitXor, Op::Shl, Op::Shr};
const Op kIntUnary[] = {Op::Neg, Op::Abs, Op::Sign, Op::BitNot};
const Op kCompare[] = {Op::Lt, Op::Le, Op::Gt, Op::Ge, Op::Eq, Op::Ne};

bool is_approximate(Op op) { return vm::ulp_bound_vs_libm(op) > 0; }

struct Case {
  Program program;
  std::vector<std::vector<uint32_t>> input_values;  // per slot: count lanes, 1 for uniforms
  size_t count = 0;
};

class RandomGraph {
 public:
  RandomGraph(uint64_t seed, bool exact_only, bool guards) : rng_(seed), exact_only_(exact_only), guards_(guards) {}

  Case build(size_t count, int steps, double trace_fraction) {
    Case c;
    c.count = count;
    Program& p = c.program;
    GraphBuilder b(p.graph);
    builder_ = &b;
    graph_ = &p.graph;
    const struct { const char* name; InputKind kind; Type type; } slots[] = {
        {"x", InputKind::PerPixel, Type::F32},     {"y", InputKind::PerPixel, Type::F32},
        {"fragCoord", InputKind::FragCoord, Type::F32}, {"i", InputKind::PerPixel, Type::I32},
        {"u", InputKind::PerPixel, Type::U32},     {"hitMask", InputKind::PerPixel, Type::Bool},
        {"iTime", InputKind::Uniform, Type::F32},  {"iFrame", InputKind::Uniform, Type::I32},
        {"uSeed", InputKind::Uniform, Type::U32}};
    for (uint32_t s = 0; s < std::size(slots); ++s) {
      p.inputs.push_back({slots[s].name, 0, slots[s].kind, slots[s].type});
      c.input_values.push_back(make_values(slots[s].type, slots[s].kind == InputKind::Uniform ? 1 : count, s));
      add(b.input(s, slots[s].type));
    }
    for (float v : {0.0f, -0.0f, 1.0f, -1.5f, 0.5f, 2.0f, 3.0f, 100.0f, 1e-40f, 1e30f, kInf, -kInf, kNaN, 10.0f,
                    300.0f, 700.0f})
      add(b.constant_f32(v));
    for (int32_t v : {0, 1, -1, 3, 7, 31, INT32_MIN, INT32_MAX}) add(b.constant_i32(v));
    for (uint32_t v : {0u, 1u, 5u, 0xffffffffu, 0x80000000u}) add(b.constant_u32(v));
    add(b.constant_bool(true));
    add(b.constant_bool(false));

    for (int k = 0; k < steps; ++k) {
      if (guards_ && k % 12 == 0) {
        b.guard = (pick_int(3) == 0 || pool_[3].empty()) ? kNoNode : pick(Type::Bool);
        guarded_.clear();
      }
      NodeId id = random_node();
      if (b.guard != kNoNode && id != kNoNode && p.graph[id].guard == b.guard) guarded_.push_back(id);
    }
    b.guard = kNoNode;

    // Trace: a fraction of the non-constant nodes, plus bit-exact float views of the
    // integer ones so the test can read their values back.
    const size_t original = p.graph.size();
    std::bernoulli_distribution take(trace_fraction);
    for (NodeId id = 0; id < original; ++id) {
      const Node& n = p.graph[id];
      if (n.op == Op::Const || !take(rng_)) continue;
      p.trace.push_back(id);
      if (n.type == Type::I32 || n.type == Type::U32) {
        // Exact views of the 32 bits as two 16-bit halves, converted to float.
        b.fold_constants = false;
        NodeId bits = n.type == Type::U32 ? id : b.make(Op::Bitcast, Type::U32, {id});
        NodeId lo = b.make(Op::BitAnd, Type::U32, {bits, b.constant_u32(0xffffu)});
        NodeId hi = b.make(Op::Shr, Type::U32, {bits, b.constant_u32(16u)});
        p.trace.push_back(b.make(Op::Convert, Type::F32, {lo}));
        p.trace.push_back(b.make(Op::Convert, Type::F32, {hi}));
        int_views_[id] = {p.trace.size() - 2, p.trace.size() - 1};
      }
    }
    Output color{"fragColor", {}, {}};
    for (int k = 0; k < 4; ++k) color.components.push_back(pick(Type::F32));
    p.outputs.push_back(color);
    p.outputs.push_back({"aux", {pick(Type::I32), pick(Type::Bool)}, {}});
    return c;
  }

 private:
  int pick_int(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }
  static int type_index(Type t) { return static_cast<int>(t); }
  void add(NodeId id) {
    if (id != kNoNode) pool_[type_index(graph_->nodes.at(id).type)].push_back(id);
  }
  // Mostly recent values, so that chains grow deep.
  NodeId pick(Type t) {
    const std::vector<NodeId>& v = pool_[type_index(t)];
    if (!guarded_.empty() && pick_int(3) == 0) {
      for (int tries = 0; tries < 4; ++tries) {
        NodeId g = guarded_[static_cast<size_t>(pick_int(static_cast<int>(guarded_.size())))];
        if (graph_->nodes.at(g).type == t) return g;
      }
    }
    if (pick_int(3) != 0) {
      size_t window = std::min<size_t>(v.size(), 12);
      return v[v.size() - 1 - static_cast<size_t>(pick_int(static_cast<int>(window)))];
    }
    return v[static_cast<size_t>(pick_int(static_cast<int>(v.size())))];
  }
  Type int_type() { return pick_int(2) ? Type::I32 : Type::U32; }

  NodeId random_node() {
    GraphBuilder& b = *builder_;
    NodeId id = kNoNode;
    switch (pick_int(exact_only_ ? 10 : 12)) {
      case 0:
      case 1: {
        Op op = kFloatBinary[pick_int(exact_only_ ? 7 : 9)];
        id = b.make(op, Type::F32, {pick(Type::F32), pick(Type::F32)});
        break;
      }
      case 2: {
        Op op = kFloatUnary[pick_int(exact_only_ ? 11 : static_cast<int>(std::size(kFloatUnary)))];
        id = b.make(op, Type::F32, {pick(Type::F32)});
        break;
      }
      case 3: {
        Type t = int_type();
        id = pick_int(4) ? b.make(kIntBinary[pick_int(12)], t, {pick(t), pick(t)})
                         : b.make(kIntUnary[pick_int(4)], t, {pick(t)});
        break;
      }
      case 4: {
        Type t = std::array<Type, 4>{Type::F32, Type::I32, Type::U32, Type::Bool}[static_cast<size_t>(pick_int(4))];
        Op op = t == Type::Bool ? (pick_int(2) ? Op::Eq : Op::Ne) : kCompare[pick_int(6)];
        id = b.make(op, Type::Bool, {pick(t), pick(t)});
        break;
      }
      case 5: {
        const Op ops[] = {Op::And, Op::Or, Op::Xor, Op::Not};
        Op op = ops[pick_int(4)];
        if (op == Op::Not) id = b.make(op, Type::Bool, {pick(Type::Bool)});
        else if (guards_ && b.guard != kNoNode && pick_int(2) && op == Op::And)
          id = b.make(op, Type::Bool, {b.guard, pick(Type::Bool)});
        else id = b.make(op, Type::Bool, {pick(Type::Bool), pick(Type::Bool)});
        break;
      }
      case 6: {
        Type t = std::array<Type, 4>{Type::F32, Type::I32, Type::U32, Type::Bool}[static_cast<size_t>(pick_int(4))];
        NodeId cond = (guards_ && b.guard != kNoNode && pick_int(2)) ? b.guard : pick(Type::Bool);
        id = b.make(Op::Select, t, {cond, pick(t), pick(t)});
        break;
      }
      case 7: {
        const Type types[] = {Type::F32, Type::I32, Type::U32, Type::Bool};
        Type from = types[pick_int(4)], to = types[pick_int(4)];
        if (from == to) to = from == Type::F32 ? Type::I32 : Type::F32;
        id = b.make(Op::Convert, to, {pick(from)});
        break;
      }
      case 8: {
        const Type types[] = {Type::F32, Type::I32, Type::U32};
        Type from = types[pick_int(3)], to = types[pick_int(3)];
        NodeId arg = pick(from);
        // The executor gives every NaN one bit pattern; the interpreter's payloads depend
        // on its compiler, so keep NaNs away from float-to-int bitcasts here.
        if (from == Type::F32 && to != Type::F32)
          arg = b.make(Op::Select, Type::F32, {b.make(Op::IsNan, Type::Bool, {arg}), b.constant_f32(1.0f), arg});
        id = b.make(Op::Bitcast, to, {arg});
        break;
      }
      case 9:
        id = b.make(pick_int(2) ? Op::IsNan : Op::IsInf, Type::Bool, {pick(Type::F32)});
        break;
      case 10:
        id = b.make(Op::Texture, Type::F32, {pick(Type::F32), pick(Type::F32), pick(Type::F32)},
                    static_cast<uint32_t>(pick_int(16)));
        break;
      default: {
        Op op = kFloatUnary[11 + pick_int(static_cast<int>(std::size(kFloatUnary)) - 11)];
        id = b.make(op, Type::F32, {pick(Type::F32)});
        break;
      }
    }
    add(id);
    return id;
  }

  std::vector<uint32_t> make_values(Type t, size_t n, uint32_t slot) {
    std::vector<uint32_t> v(n);
    std::uniform_real_distribution<float> small(-4.0f, 4.0f), wide(-200.0f, 200.0f), unit(0.0f, 1.0f);
    const float specials[] = {0.0f, -0.0f, kInf, -kInf, kNaN, 1e-40f, -1e-42f, 1e30f, -3e38f, 1.0f, -1.0f, 0.5f};
    for (size_t i = 0; i < n; ++i) {
      switch (t) {
        case Type::F32: {
          float f;
          if (slot == 2) f = float(i % 97) + 0.5f;  // fragCoord-like, coherent
          else {
            switch (pick_int(6)) {
              case 0: f = specials[pick_int(12)]; break;
              case 1: f = wide(rng_); break;
              case 2: f = unit(rng_); break;
              default: f = small(rng_); break;
            }
          }
          v[i] = std::bit_cast<uint32_t>(f);
          break;
        }
        case Type::I32:
        case Type::U32: {
          const uint32_t edge[] = {0u, 1u, 0xffffffffu, 0x80000000u, 0x7fffffffu, 31u, 32u};
          v[i] = pick_int(4) == 0 ? edge[pick_int(7)]
                                  : (pick_int(2) ? static_cast<uint32_t>(pick_int(21) - 10) : uint32_t(rng_()));
          break;
        }
        case Type::Bool: v[i] = ((i / 64) % 3 == 0) ? 1u : 0u; break;  // coherent masks
      }
    }
    return v;
  }

  std::mt19937_64 rng_;
  bool exact_only_, guards_;
  GraphBuilder* builder_ = nullptr;
  Graph* graph_ = nullptr;
  std::vector<NodeId> pool_[4];
  std::vector<NodeId> guarded_;

 public:
  // For each traced integer node: trace indices of its low and high 16 bits as floats.
  std::map<NodeId, std::pair<size_t, size_t>> int_views_;
};

struct Result {
  std::vector<std::vector<float>> outputs, trace;
};

Result run(const Case& c, ExecutorOptions options, const TextureSampler* sampler, bool with_trace = true) {
  Executor ex(c.program, options);
  Result r;
  r.outputs.assign(ex.output_plane_count(), std::vector<float>(c.count, -7.0f));
  if (with_trace) r.trace.assign(c.program.trace.size(), std::vector<float>(c.count, -7.0f));
  std::vector<const void*> in;
  for (const auto& v : c.input_values) in.push_back(v.data());
  std::vector<float*> out, tr;
  for (auto& v : r.outputs) out.push_back(v.data());
  for (auto& v : r.trace) tr.push_back(v.data());
  ex.run(c.count, in, out, tr, sampler);
  return r;
}

bool same_bits(const Result& a, const Result& b) {
  auto eq = [](const std::vector<std::vector<float>>& x, const std::vector<std::vector<float>>& y) {
    if (x.size() != y.size()) return false;
    for (size_t i = 0; i < x.size(); ++i)
      if (x[i].size() != y[i].size() || std::memcmp(x[i].data(), y[i].data(), x[i].size() * sizeof(float)))
        return false;
    return true;
  };
  return eq(a.outputs, b.outputs) && eq(a.trace, b.trace);
}

std::vector<Value> interpret_lane(const Case& c, size_t lane) {
  std::vector<Value> in;
  for (size_t s = 0; s < c.input_values.size(); ++s)
    in.push_back(Value{c.input_values[s].size() == 1 ? c.input_values[s][0] : c.input_values[s][lane]});
  return interpret(c.program.graph, in, [](int ch, int comp, float u, float v, float lod, bool fetch) {
    return FormulaSampler::at(ch, comp, u, v, lod, fetch);
  });
}

float as_plane_value(Type t, Value v) {
  switch (t) {
    case Type::F32: return std::isnan(v.as_f()) ? kNaN : v.as_f();  // planes hold one NaN
    case Type::I32: return float(v.as_i());
    case Type::U32: return float(v.as_u());
    case Type::Bool: return v.as_b() ? 1.0f : 0.0f;
  }
  return 0;
}

// Every traced and output value equals the interpreter's, bit for bit (graphs of exact ops).
void expect_matches_interpreter(const Case& c, const Result& r) {
  const Program& p = c.program;
  size_t mismatches = 0;
  for (size_t lane = 0; lane < c.count; ++lane) {
    std::vector<Value> ref = interpret_lane(c, lane);
    for (size_t t = 0; t < p.trace.size(); ++t) {
      NodeId id = p.trace[t];
      float want = as_plane_value(p.graph[id].type, ref[id]);
      if (std::bit_cast<uint32_t>(want) != std::bit_cast<uint32_t>(r.trace[t][lane]) && mismatches++ < 5)
        ADD_FAILURE() << "trace " << t << " node " << id << " (" << op_name(p.graph[id].op) << ") lane " << lane
                      << ": executor " << r.trace[t][lane] << " interpreter " << want << " arg0 node "
                      << p.graph[id].arg(0) << " " << op_name(p.graph[p.graph[id].arg(0)].op) << " "
                      << type_name(p.graph[p.graph[id].arg(0)].type) << " = " << ref[p.graph[id].arg(0)].bits;
    }
    size_t plane = 0;
    for (const Output& o : p.outputs)
      for (NodeId id : o.components) {
        float want = as_plane_value(p.graph[id].type, ref[id]);
        if (std::bit_cast<uint32_t>(want) != std::bit_cast<uint32_t>(r.outputs[plane][lane]) && mismatches++ < 5)
          ADD_FAILURE() << "output plane " << plane << " lane " << lane;
        ++plane;
      }
  }
  EXPECT_EQ(mismatches, 0u);
}

TEST(ExecutorTest, ExactOpsMatchTheInterpreterBitForBit) {
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    RandomGraph g(seed, /*exact_only=*/true, /*guards=*/false);
    Case c = g.build(700, 400, 1.0);
    FormulaSampler sampler;
    Result r = run(c, {}, &sampler);
    expect_matches_interpreter(c, r);
  }
}

// With every node traced, each value can be checked against eval_op applied to the
// executor's own operand values: exact ops bit for bit, approximated ones within their
// documented bound (errors are not compounded along chains).
TEST(ExecutorTest, EveryOpAgreesWithEvalOpWithinItsBound) {
  for (uint64_t seed = 11; seed <= 16; ++seed) {
    RandomGraph g(seed, /*exact_only=*/false, /*guards=*/false);
    Case c = g.build(600, 500, 1.0);
    FormulaSampler sampler;
    Result r = run(c, {}, &sampler);
    const Program& p = c.program;
    const Graph& gr = p.graph;
    // Bits of every traced node per lane: floats and bools from their planes, integers
    // from their two 16-bit views.
    std::vector<int64_t> plane_of(gr.size(), -1);
    for (size_t t = 0; t < p.trace.size(); ++t)
      if (plane_of[p.trace[t]] < 0) plane_of[p.trace[t]] = static_cast<int64_t>(t);
    auto bits = [&](NodeId id, size_t lane, uint32_t* out) {
      const Node& n = gr[id];
      if (n.op == Op::Const) return *out = n.imm, true;
      if (n.type == Type::I32 || n.type == Type::U32) {
        auto it = g.int_views_.find(id);
        if (it == g.int_views_.end()) return false;
        *out = uint32_t(r.trace[it->second.first][lane]) | (uint32_t(r.trace[it->second.second][lane]) << 16);
        return true;
      }
      if (plane_of[id] < 0) return false;
      float f = r.trace[static_cast<size_t>(plane_of[id])][lane];
      *out = n.type == Type::Bool ? (f != 0.0f ? 1u : 0u) : std::bit_cast<uint32_t>(f);
      return true;
    };
    size_t checked = 0, failures = 0;
    for (NodeId id = 0; id < gr.size(); ++id) {
      const Node& n = gr[id];
      if (n.op == Op::Const || n.op == Op::Input || plane_of[id] < 0) continue;
      for (size_t lane = 0; lane < c.count; ++lane) {
        uint32_t got, a[3] = {0, 0, 0};
        bool ok = bits(id, lane, &got);
        for (int k = 0; k < n.num_args && ok; ++k) ok = bits(n.arg(k), lane, &a[k]);
        if (!ok) continue;
        Value want = n.op == Op::Texture
                         ? Value::f(FormulaSampler::at(int(n.imm / 4), int(n.imm % 4), Value{a[0]}.as_f(),
                                                       Value{a[1]}.as_f(), Value{a[2]}.as_f()))
                         : eval_op(n.op, n.type, operand_type(gr, n), Value{a[0]}, Value{a[1]}, Value{a[2]});
        ++checked;
        // NaN payloads are unspecified (see executor.cpp): any NaN matches any NaN.
        const bool both_nan = n.type == Type::F32 && std::isnan(want.as_f()) && std::isnan(Value{got}.as_f());
        bool good = is_approximate(n.op)
                        ? ulp_distance(want.as_f(), Value{got}.as_f()) <= vm::ulp_bound_vs_libm(n.op)
                        : (want.bits == got || both_nan);
        if (!good && failures++ < 5)
          ADD_FAILURE() << op_name(n.op) << " on " << type_name(operand_type(gr, n)) << " lane " << lane << " args "
                        << std::hexfloat << Value{a[0]}.as_f() << ", " << Value{a[1]}.as_f() << ": got "
                        << Value{got}.as_f() << " (" << got << ") want " << want.as_f() << " (" << want.bits << ")";
      }
    }
    EXPECT_EQ(failures, 0u) << "seed " << seed;
    EXPECT_GT(checked, 100000u);
  }
}

TEST(ExecutorTest, ResultsAreIdenticalForAnyThreadCountAndChunkSize) {
  RandomGraph g(21, /*exact_only=*/false, /*guards=*/true);
  Case c = g.build(1500, 400, 0.7);
  FormulaSampler sampler;
  Result base = run(c, {1, 256}, &sampler);
  for (int threads : {1, 2, 3})
    for (size_t chunk : {1, 7, 64, 100, 256, 2048}) {
      EXPECT_TRUE(same_bits(base, run(c, {threads, chunk}, &sampler))) << threads << " threads, chunk " << chunk;
      Result untraced = run(c, {threads, chunk}, &sampler, /*with_trace=*/false);
      untraced.trace = base.trace;
      EXPECT_TRUE(same_bits(base, untraced)) << "no trace, " << threads << " threads, chunk " << chunk;
    }
}

Program without_guards(Program p) {
  for (Node& n : p.graph.nodes) n.guard = kNoNode;
  return p;
}

// Random guards, random trace subsets: whatever the guards say, skipping must never
// change a traced or output value.
TEST(ExecutorTest, GuardSkippingNeverChangesResults) {
  for (uint64_t seed = 31; seed <= 38; ++seed) {
    RandomGraph g(seed, /*exact_only=*/true, /*guards=*/true);
    Case c = g.build(900, 400, 0.3);
    FormulaSampler sampler;
    Result skipped = run(c, {2, 64}, &sampler);
    Case plain = c;
    plain.program = without_guards(c.program);
    EXPECT_TRUE(same_bits(skipped, run(plain, {2, 64}, &sampler))) << "seed " << seed;
    expect_matches_interpreter(c, skipped);
    Result untraced = run(c, {2, 64}, &sampler, /*with_trace=*/false);  // skips the most
    untraced.trace = skipped.trace;
    EXPECT_TRUE(same_bits(skipped, untraced)) << "seed " << seed;
  }
}

// One lookup of each form on the same lanes: the executor hands texelFetch (kTexelFetch in
// the immediate) to the sampler's fetch and the rest to its sample, as the interpreter does.
TEST(ExecutorTest, TexelFetchAndSampleReachTheirOwnSamplerCalls) {
  Case c;
  c.count = 100;
  Program& p = c.program;
  GraphBuilder b(p.graph);
  p.inputs.push_back({"x", 0, InputKind::PerPixel, Type::F32});
  std::vector<uint32_t> xs(c.count);
  for (size_t i = 0; i < c.count; ++i) xs[i] = std::bit_cast<uint32_t>(float(i % 7));
  c.input_values = {xs};
  const NodeId x = b.input(0, Type::F32), level = b.constant_f32(0.0f);
  const NodeId sampled = b.make(Op::Texture, Type::F32, {x, x, level}, 2 * 4 + 1);
  const NodeId fetched = b.make(Op::Texture, Type::F32, {x, x, level}, 2 * 4 + 1 + kTexelFetch);
  p.outputs.push_back({"fragColor", {sampled, fetched, x, x}, {}});
  p.trace = {sampled, fetched};
  FormulaSampler sampler;
  const Result r = run(c, {2, 64}, &sampler);
  expect_matches_interpreter(c, r);
  for (size_t i = 0; i < c.count; ++i) {
    EXPECT_EQ(r.trace[0][i], FormulaSampler::at(2, 1, float(i % 7), float(i % 7), 0.0f));
    EXPECT_EQ(r.trace[1][i], FormulaSampler::at(2, 1, float(i % 7), float(i % 7), 0.0f, true));
  }
}

// An unrolled loop as the front end writes it: iteration k runs under active[k], its
// results merge through select(active[k], new, old). Pixels leave after a coherent,
// per-pixel number of iterations, so whole chunks finish early and their remaining
// iterations (texture lookups included) are skipped.
Case unrolled_loop(size_t count, int iterations) {
  Case c;
  c.count = count;
  Program& p = c.program;
  GraphBuilder b(p.graph);
  p.inputs.push_back({"x", 0, InputKind::PerPixel, Type::F32});
  p.inputs.push_back({"n", 0, InputKind::PerPixel, Type::F32});
  std::vector<uint32_t> xs(count), ns(count);
  for (size_t i = 0; i < count; ++i) {
    xs[i] = std::bit_cast<uint32_t>(float(i) * 0.01f);
    ns[i] = std::bit_cast<uint32_t>(float((i / 128) % 9));  // iterations this pixel runs
  }
  c.input_values = {xs, ns};
  NodeId x = b.input(0, Type::F32), n = b.input(1, Type::F32);
  NodeId t = b.constant_f32(1.0f);
  NodeId active = b.make(Op::Lt, Type::Bool, {b.constant_f32(0.0f), n});
  for (int k = 0; k < iterations; ++k) {
    b.guard = active;
    b.loop = {0, k};
    NodeId s = b.make(Op::Texture, Type::F32, {x, t, b.constant_f32(0.0f)}, 1);
    NodeId t_new = b.make(Op::Add, Type::F32, {b.make(Op::Mul, Type::F32, {t, b.constant_f32(0.5f)}), s});
    NodeId more = b.make(Op::Lt, Type::Bool, {b.constant_f32(float(k + 1)), n});
    b.guard = kNoNode;
    t = b.make(Op::Select, Type::F32, {active, t_new, t});
    active = b.make(Op::And, Type::Bool, {active, more});
  }
  p.outputs.push_back({"fragColor", {t, t, x, n}, {}});
  p.trace = {t};
  return c;
}

TEST(ExecutorTest, FinishedLoopIterationsAreSkipped) {
  const size_t count = 128 * 9 * 3;
  const int iterations = 12;
  Case c = unrolled_loop(count, iterations);
  FormulaSampler with_skip, without_skip;
  Result skipped = run(c, {2, 128, 128}, &with_skip);  // traced chunks of 128 lanes too
  Case plain = c;
  plain.program = without_guards(c.program);
  Result full = run(plain, {2, 128, 128}, &without_skip);
  EXPECT_TRUE(same_bits(skipped, full));
  expect_matches_interpreter(c, skipped);
  // Chunks of 128 lanes share n, so iteration k samples exactly the chunks with n > k.
  size_t expected = 0;
  for (size_t chunk = 0; chunk < count / 128; ++chunk)
    expected += 128 * std::min<size_t>(chunk % 9, iterations);
  EXPECT_EQ(with_skip.lanes(), expected);
  EXPECT_EQ(without_skip.lanes(), count * iterations);
}

// The inputs of the loop tests below: per pixel, x = i * scale + offset and n, the
// iterations the pixel runs (0..10), constant over runs of `run` lanes except on every
// `stray`th lane.
Case loop_inputs(size_t count, float scale, float offset, size_t run, size_t stray) {
  Case c;
  c.count = count;
  c.program.inputs.push_back({"x", 0, InputKind::PerPixel, Type::F32});
  c.program.inputs.push_back({"n", 0, InputKind::PerPixel, Type::F32});
  std::vector<uint32_t> xs(count), ns(count);
  for (size_t i = 0; i < count; ++i) {
    xs[i] = std::bit_cast<uint32_t>(float(i) * scale + offset);
    ns[i] = std::bit_cast<uint32_t>(float(i % stray == 0 ? i % 11 : (i / run) % 11));
  }
  c.input_values = {xs, ns};
  return c;
}

// Loop-carried selects computed in place (the result takes the 'false' operand's slot;
// chunks where the condition is false everywhere skip the call): pixels run 0..10
// iterations, in runs of 40 lanes with scattered exceptions, so chunks are all-active,
// mixed and all-finished; two carried variables, one of them read after the loop by a
// second select. Every chunk size and thread count gives the interpreter's bits.
TEST(ExecutorTest, InPlaceLoopSelectsKeepEveryLane) {
  Case c = loop_inputs(3000, 0.37f, -100.0f, 40, 13);
  Program& p = c.program;
  GraphBuilder b(p.graph);
  const NodeId x = b.input(0, Type::F32), n = b.input(1, Type::F32);
  NodeId t = b.make(Op::Mul, Type::F32, {x, b.constant_f32(0.25f)}), u = b.make(Op::Abs, Type::F32, {x});
  NodeId active = b.make(Op::Lt, Type::Bool, {b.constant_f32(0.0f), n});
  for (int k = 0; k < 10; ++k) {
    b.guard = active;
    b.loop = {0, k};
    const NodeId t_new = b.make(Op::Add, Type::F32, {b.make(Op::Mul, Type::F32, {t, b.constant_f32(0.5f)}), u});
    const NodeId u_new = b.make(Op::Sub, Type::F32, {u, b.make(Op::Mul, Type::F32, {t_new, b.constant_f32(0.125f)})});
    const NodeId more = b.make(Op::Lt, Type::Bool, {b.constant_f32(float(k + 1)), n});
    b.guard = kNoNode;
    t = b.make(Op::Select, Type::F32, {active, t_new, t});
    u = b.make(Op::Select, Type::F32, {active, u_new, u});
    active = b.make(Op::And, Type::Bool, {active, more});
  }
  const NodeId big = b.make(Op::Gt, Type::Bool, {t, b.constant_f32(3.0f)});
  const NodeId v = b.make(Op::Select, Type::F32, {big, t, u});
  p.outputs.push_back({"fragColor", {t, u, v, n}, {}});
  p.trace = {u};
  FormulaSampler sampler;
  const Result base = run(c, {1, 256}, &sampler);
  expect_matches_interpreter(c, base);
  for (int threads : {1, 2})
    for (size_t chunk : {1, 7, 16, 40, 64, 100, 256}) {
      EXPECT_TRUE(same_bits(base, run(c, {threads, chunk, chunk}, &sampler))) << threads << " threads, chunk " << chunk;
      Result untraced = run(c, {threads, chunk}, &sampler, /*with_trace=*/false);
      untraced.trace = base.trace;
      EXPECT_TRUE(same_bits(base, untraced)) << "no trace, " << threads << " threads, chunk " << chunk;
    }
}

// Runs without trace of c on 1 and 2 threads at each chunk size, with its guards and
// without, all give the interpreter's bits.
void expect_untraced_runs_match_interpreter(const Case& c, std::initializer_list<size_t> chunks) {
  FormulaSampler sampler;
  const Result base = run(c, {1, 256}, &sampler, /*with_trace=*/false);
  expect_matches_interpreter(c, base);
  Case plain = c;
  plain.program = without_guards(c.program);
  for (int threads : {1, 2})
    for (size_t chunk : chunks) {
      EXPECT_TRUE(same_bits(base, run(c, {threads, chunk}, &sampler, /*with_trace=*/false)))
          << threads << " threads, chunk " << chunk;
      EXPECT_TRUE(same_bits(base, run(plain, {threads, chunk}, &sampler, /*with_trace=*/false)))
          << "without guards, " << threads << " threads, chunk " << chunk;
    }
}

// Loop-carried updates x' = select(active, first(a, b), x) whose first op is read by the
// select alone run as one fused in-place kernel: float Add Sub Mul Min Max with the
// carried value on either side or not at all, and an int counter. Pixels run 0..10
// iterations in runs with scattered exceptions (all-active, mixed and finished chunks).
TEST(ExecutorTest, LoopUpdatesMergeInTheirSelect) {
  Case c = loop_inputs(2000, 0.013f, -9.0f, 60, 17);
  Program& p = c.program;
  GraphBuilder b(p.graph);
  const NodeId x = b.input(0, Type::F32), n = b.input(1, Type::F32);
  const NodeId step = b.make(Op::Mul, Type::F32, {x, b.constant_f32(0.01f)});
  NodeId sum = b.make(Op::Abs, Type::F32, {x}), diff = x, prod = x, low = x, high = x;
  NodeId count = b.constant_i32(0);
  NodeId active = b.make(Op::Lt, Type::Bool, {b.constant_f32(0.0f), n});
  std::vector<NodeId> updates;
  for (int k = 0; k < 10; ++k) {
    b.guard = active;
    b.loop = {0, k};
    const NodeId more = b.make(Op::Lt, Type::Bool, {b.constant_f32(float(k + 1)), n});
    const NodeId u[] = {b.make(Op::Add, Type::F32, {sum, step}), b.make(Op::Sub, Type::F32, {b.constant_f32(1.5f), diff}),
                        b.make(Op::Mul, Type::F32, {prod, b.constant_f32(1.25f)}), b.make(Op::Min, Type::F32, {step, low}),
                        b.make(Op::Max, Type::F32, {high, step}),
                        b.make(Op::Add, Type::I32, {count, b.constant_i32(1)})};
    updates.insert(updates.end(), std::begin(u), std::end(u));
    b.guard = kNoNode;
    sum = b.make(Op::Select, Type::F32, {active, u[0], sum});
    diff = b.make(Op::Select, Type::F32, {active, u[1], diff});
    prod = b.make(Op::Select, Type::F32, {active, u[2], prod});
    low = b.make(Op::Select, Type::F32, {active, u[3], low});
    high = b.make(Op::Select, Type::F32, {active, u[4], high});
    count = b.make(Op::Select, Type::I32, {active, u[5], count});
    active = b.make(Op::And, Type::Bool, {active, more});
  }
  const NodeId total = b.make(Op::Add, Type::F32, {b.make(Op::Add, Type::F32, {sum, diff}), b.make(Op::Add, Type::F32, {low, high})});
  p.outputs.push_back({"fragColor", {total, prod, b.make(Op::Convert, Type::F32, {count}), n}, {}});
  size_t standalone = 0;
  for (const exec::Instruction& in : exec::build_plan(p, false).instructions)
    standalone += std::find(updates.begin(), updates.end(), in.node) != updates.end();
  // Only iteration 0's Sub, Mul, Min and Max: their carried value is the input x itself,
  // which has no slot to update in place.
  EXPECT_EQ(standalone, 4u) << "of " << updates.size() << " updates";
  expect_untraced_runs_match_interpreter(c, {1, 7, 60, 64, 256});
}

// A loop with `break` as the front end writes it: hit = active && cond, broken' = broken
// || hit, active' = active && !broken'. The break flags have no guard of their own; read
// only through the next active mask and the next flag, they are skipped with the
// iterations once a chunk has left the loop, and every lane still gets the interpreter's
// bits.
TEST(ExecutorTest, BreakFlagsAreSkippedWithTheirIterations) {
  Case c;
  c.count = 3000;
  Program& p = c.program;
  GraphBuilder b(p.graph);
  p.inputs.push_back({"x", 0, InputKind::PerPixel, Type::F32});
  std::vector<uint32_t> xs(c.count);
  for (size_t i = 0; i < c.count; ++i) xs[i] = std::bit_cast<uint32_t>(float((i / 50) % 17) * 0.5f + 0.01f * float(i % 3));
  c.input_values = {xs};
  const NodeId x = b.input(0, Type::F32);
  NodeId t = b.constant_f32(0.0f), escaped = b.constant_f32(-1.0f);
  NodeId active = b.make(Op::Lt, Type::Bool, {b.constant_f32(-1.0f), x});  // every lane enters
  NodeId broken = b.make(Op::Gt, Type::Bool, {x, b.constant_f32(100.0f)});  // false everywhere
  std::vector<NodeId> break_flags;
  for (int k = 0; k < 12; ++k) {
    b.guard = active;
    b.loop = {0, k};
    const NodeId t_new = b.make(Op::Add, Type::F32, {t, b.constant_f32(0.5f)});
    const NodeId cond = b.make(Op::Gt, Type::Bool, {t_new, x});
    b.guard = kNoNode;
    t = b.make(Op::Select, Type::F32, {active, t_new, t});
    const NodeId hit = b.make(Op::And, Type::Bool, {active, cond});
    escaped = b.make(Op::Select, Type::F32, {hit, b.constant_f32(float(k)), escaped});
    broken = b.make(Op::Or, Type::Bool, {broken, hit});
    break_flags.push_back(broken);
    active = b.make(Op::And, Type::Bool, {active, b.make(Op::Not, Type::Bool, {broken})});
  }
  p.outputs.push_back({"fragColor", {t, escaped, x, x}, {}});
  const exec::Plan plan = exec::build_plan(p, false);
  size_t skippable_flags = 0;
  for (const exec::Instruction& in : plan.instructions)
    if (std::find(break_flags.begin(), break_flags.end(), in.node) != break_flags.end()) skippable_flags += in.skip_flag >= 0;
  EXPECT_GE(skippable_flags, break_flags.size() - 1);  // the first iteration's runs in every chunk
  expect_untraced_runs_match_interpreter(c, {1, 7, 50, 64, 256});
}

TEST(ExecutorTest, UniformsBroadcastAndNullPlanesAreNotWritten) {
  Program p;
  GraphBuilder b(p.graph);
  p.inputs.push_back({"iTime", 0, InputKind::Uniform, Type::F32});
  p.inputs.push_back({"x", 0, InputKind::PerPixel, Type::F32});
  NodeId time = b.input(0, Type::F32), x = b.input(1, Type::F32);
  NodeId sin_t = b.make(Op::Sin, Type::F32, {time});  // uniform: C library, once per run
  NodeId y = b.make(Op::Add, Type::F32, {x, sin_t});
  p.outputs.push_back({"fragColor", {y, sin_t, x, b.constant_f32(0.25f)}, {}});
  p.trace = {sin_t, y, x};
  Executor ex(p, {1, 3});
  const float t = 0.7f;
  std::vector<float> xs = {1, 2, 3, 4, 5};
  const void* in[] = {&t, xs.data()};
  std::vector<float> o0(5, -1), o1(5, -1), o3(5, -1), t0(5, -1), t2(5, -1);
  float* outs[] = {o0.data(), o1.data(), nullptr, o3.data()};
  float* traces[] = {t0.data(), nullptr, t2.data()};
  ex.run(5, in, outs, traces);
  for (size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(o0[i], xs[i] + std::sin(t));
    EXPECT_EQ(o1[i], std::sin(t));
    EXPECT_EQ(o3[i], 0.25f);
    EXPECT_EQ(t0[i], std::sin(t));
    EXPECT_EQ(t2[i], xs[i]);
  }
  const void* missing[] = {&t, nullptr};
  EXPECT_THROW(ex.run(5, missing, outs, traces), std::invalid_argument);
}


// --- compiled shaders ------------------------------------------------------------------

// Plausible per-lane values for every input a shader reads, over a grid of sample
// positions spread across a 960x640 image.
// `program` with every computed node traced: its plan fuses nothing, the fusion tests'
// yardstick for the instruction count.
Program traced_everywhere(Program program) {
  for (NodeId id = 0; id < program.graph.size(); ++id)
    if (program.graph[id].op != Op::Const && program.graph[id].op != Op::Input) program.trace.push_back(id);
  return program;
}

Case shader_case(Program program, size_t grid_w, size_t grid_h) {
  Case c;
  c.count = grid_w * grid_h;
  c.program = std::move(program);
  const Program& p = c.program;
  for (const InputSlot& in : p.inputs) {
    const bool uniform = in.kind == InputKind::Uniform;
    std::vector<uint32_t> v(uniform ? 1 : c.count);
    for (size_t lane = 0; lane < v.size(); ++lane) {
      const float px = (float(lane % grid_w) + 0.37f) * 960.0f / float(grid_w);
      const float py = (float(lane / grid_w) + 0.61f) * 640.0f / float(grid_h);
      float f = 0.0f;
      const float dir[3] = {(px - 480.0f) / 640.0f, (py - 320.0f) / 640.0f, 1.0f};
      const float inv = 1.0f / std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + 1.0f);
      const int comp = std::clamp(in.component, 0, 2);
      if (in.kind == InputKind::FragCoord) f = in.component == 0 ? px : py;
      else if (in.name == "iResolution") f = std::array<float, 3>{960.0f, 640.0f, 1.0f}[size_t(comp)];
      else if (in.name == "iTime") f = 1.75f;
      else if (in.name == "iTimeDelta") f = 1.0f / 60.0f;
      else if (in.name.rfind("iChannelResolution", 0) == 0) f = in.component < 2 ? 256.0f : 1.0f;
      else if (in.name == "rayDir") f = dir[comp] * inv;
      else if (in.name == "rayOrigin") f = std::array<float, 3>{0.0f, 0.5f, -4.0f}[size_t(comp)];
      else if (in.name == "lightDir") f = std::array<float, 3>{0.27f, 0.72f, 0.64f}[size_t(comp)];
      else if (in.name == "hitMask") f = lane % 7 == 0 ? 0.0f : 1.0f;
      else if (in.name == "hitDistance") f = 4.0f + dir[0];
      else if (in.name == "hitUV") f = in.component == 0 ? px / 960.0f : py / 640.0f;
      else f = 0.25f * float(comp + 1) + dir[0];  // hitPosition, hitNormal, anything else
      switch (in.type) {
        case Type::F32: v[lane] = std::bit_cast<uint32_t>(f); break;
        case Type::I32:
        case Type::U32: v[lane] = in.name == "iFrame" ? 42u : static_cast<uint32_t>(lane); break;
        case Type::Bool: v[lane] = f != 0.0f; break;
      }
    }
    c.input_values.push_back(std::move(v));
  }
  return c;
}

// Without a trace, an op read only by one other (float arithmetic into float arithmetic,
// compares and bool ops into And/Or, t * t) runs inside it (exec_plan.cpp):
// every operand shape (lanes, uniforms, constants, either side) must give the bits of
// the two ops, i.e. the interpreter's.
TEST(ExecutorTest, FusedPairsGiveTheBitsOfTheirTwoOps) {
  const char* source = R"(
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float x = fragCoord.x * 0.013, y = fragCoord.y * 0.021;
  float a = x * y + iTime;
  float b = iTime - (x - 0.5) * y;
  float c = (2.0 * x - y) * (y + iTime);
  float d = x * (y * 3.0 - x) - a * 0.25;
  float e = 0.75 - fragCoord.x * fragCoord.y, f = fragCoord.y - fragCoord.x * iTime;
  float g = max(abs(x - 3.0) - 0.5, 0.0) + min(iTime, abs(y) - x);
  float h = min(max(x, y), iTime) * max(0.5, x - 7.0) - (abs(b) - y);
  bool p = (x < y && !(y > 4.0)) || (x >= iTime && y <= 1.5);
  bool q = (c > d || !p) && (b < 0.25 || e > f);
  fragColor = vec4(a + e, b * c + g, c - d + h, 1.0 / (1.0 + d * d) - f);
  if (p) fragColor.x += 1.0;
  if (q) fragColor.y -= 2.0;
  fragColor.z += length(vec3(x, y, 1.0) - vec3(0.5, iTime, x * y)) + dot(vec2(x, -y) * 3.0, vec2(x, -y) * 3.0);
}
)";
  CompileResult cr = compile_source(source, "fused.glsl");
  ASSERT_TRUE(cr.ok()) << cr.format_diagnostics();
  Program outputs_only = *cr.program;
  outputs_only.trace.clear();
  const Program every_node = traced_everywhere(outputs_only);
  ASSERT_LT(exec::build_plan(outputs_only, false).instructions.size(),
            exec::build_plan(every_node, true).instructions.size())
      << "nothing was fused";
  Case c = shader_case(outputs_only, 37, 5);
  FormulaSampler sampler;
  for (size_t chunk : {size_t(1), size_t(16), size_t(100)}) {
    Result r = run(c, {2, chunk}, &sampler, /*with_trace=*/false);
    expect_matches_interpreter(c, r);
  }
}

// Integer pairs (the hashes): wrapping Add Sub Mul, bit ops and shifts on u32 and i32
// (Shr arithmetic on i32), with lanes, uniforms and constants on either side.
TEST(ExecutorTest, FusedIntegerPairsGiveTheBitsOfTheirTwoOps) {
  const char* source = R"(
uint mix_bits(uint v) {
  uint state = v * 747796405u + 2891336453u;
  uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
  return (word >> 22u) ^ word;
}
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  uint x = uint(fragCoord.x), y = uint(fragCoord.y), f = uint(iFrame);
  uint h = mix_bits(x ^ mix_bits(y + 0x9e3779b9u));
  uint a = (h << 7u) | (h >> 25u), b = f - (x & 0xffu) * y, c = (x | f) - (y ^ h);
  int i = int(x) - 300, j = int(y) * 7 - int(f);
  int k = ((i * j) >> 3) - (j << 2), l = (i ^ -j) >> (j & 7), m = 5 - (i & j) + (j | 3);
  int s = (i - k) * (l + m), t = -1000 >> ((i - j) & 15);
  fragColor = vec4(float(h >> 9u), float(a + (b << 3u)), float(c * (h - a)),
                   float((k + l) ^ (m - s)) + float(t));
}
)";
  CompileResult cr = compile_source(source, "fused_int.glsl");
  ASSERT_TRUE(cr.ok()) << cr.format_diagnostics();
  Program outputs_only = *cr.program;
  outputs_only.trace.clear();
  const Program every_node = traced_everywhere(outputs_only);
  ASSERT_LT(exec::build_plan(outputs_only, false).instructions.size() + 10,
            exec::build_plan(every_node, true).instructions.size())
      << "integer pairs were not fused";
  Case c = shader_case(outputs_only, 37, 5);
  FormulaSampler sampler;
  for (size_t chunk : {size_t(1), size_t(16), size_t(100)}) {
    Result r = run(c, {2, chunk}, &sampler, /*with_trace=*/false);
    expect_matches_interpreter(c, r);
  }
}

// Trace planes of every type as the interpreter gives them, through the vector plane writers:
// u32 values over the whole range (beyond 2^24 a float rounds them; above 2^31 a signed
// conversion would go wrong), negative and large i32, bools, and floats with NaN.
TEST(ExecutorTest, TracePlanesOfEveryTypeHoldTheInterpretersValues) {
  const char* source = R"(
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  uint u = uint(fragCoord.x) * 2654435761u + uint(fragCoord.y) * 40503u;
  uint big = u | 0x80000000u;
  int i = int(u >> 1u) - 1073741824;
  bool b = (u & 1u) == 1u;
  float f = b ? sqrt(fragCoord.x - 20.0) : float(i) * 1e-6;
  fragColor = vec4(float(big >> 8u), float(i), b ? 1.0 : 0.0, f);
}
)";
  CompileResult cr = compile_source(source, "plane_types.glsl");
  ASSERT_TRUE(cr.ok()) << cr.format_diagnostics();
  Program outputs_only = *cr.program;
  outputs_only.trace.clear();
  Case c = shader_case(traced_everywhere(outputs_only), 61, 7);
  size_t types[4] = {};
  for (NodeId id : c.program.trace) ++types[size_t(c.program.graph[id].type)];
  for (size_t t = 0; t < 4; ++t) EXPECT_GT(types[t], 0u) << "no traced node of type " << t;
  FormulaSampler sampler;
  for (size_t chunk : {size_t(1), size_t(13), size_t(64)}) {
    Result r = run(c, {2, chunk}, &sampler);
    expect_matches_interpreter(c, r);
  }
}

// Trace transforms (what infer whitens with as the trace is stored) give, value for value,
// what WhiteningStats::apply gives on the untransformed planes: every plane type, NaN and
// ±Inf, inputs copied to planes and values computed from uniforms alone.
TEST(ExecutorTest, TraceTransformsAreTheWhiteningOfTheStoredValues) {
  const char* source = R"(
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  uint u = uint(fragCoord.x) * 2654435761u + uint(fragCoord.y) * 40503u;
  int i = int(u >> 1u) - 1073741824;
  bool b = (u & 1u) == 1u;
  float f = b ? sqrt(fragCoord.x - 20.0) : float(i) * 1e-6;
  float inf = (b ? 1.0 : -1.0) / (fragCoord.y * 0.0);
  float t = iTime * 3.0;
  fragColor = vec4(float(u >> 8u), float(i) + inf, t, f);
}
)";
  CompileResult cr = compile_source(source, "transforms.glsl");
  ASSERT_TRUE(cr.ok()) << cr.format_diagnostics();
  Program p = traced_everywhere(*cr.program);
  for (NodeId id = 0; id < p.graph.size(); ++id)
    if (p.graph[id].op == Op::Input) p.trace.push_back(id);
  const Case c = shader_case(std::move(p), 37, 5);
  WhiteningStats stats;
  stats.options.output_clamp = 2;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> scale(1e-7f, 3.0f), bias(-2.5f, 2.5f);
  for (size_t ch = 0; ch < c.program.trace.size(); ++ch) {
    ChannelWhitening w;
    w.scale = scale(rng);
    w.bias = bias(rng);
    w.nan_value = ch % 2 ? -1.0f : 0.0f;
    stats.channels.push_back(w);
  }
  std::vector<PlaneTransform> transforms;
  for (size_t ch = 0; ch < stats.size(); ++ch) transforms.push_back(whitening_transform(stats, ch));
  FormulaSampler sampler;
  const Result plain = run(c, {2, 64}, &sampler);
  bool saw_nan = false, saw_inf = false;
  for (size_t chunk : {size_t(1), size_t(13), size_t(64)}) {
    Executor ex(c.program, {2, chunk});
    std::vector<std::vector<float>> trace(c.program.trace.size(), std::vector<float>(c.count, -7.0f));
    std::vector<float> outputs(ex.output_plane_count() * c.count);
    std::vector<const void*> in;
    for (const auto& v : c.input_values) in.push_back(v.data());
    std::vector<float*> out, tr;
    for (size_t o = 0; o < ex.output_plane_count(); ++o) out.push_back(outputs.data() + o * c.count);
    for (auto& v : trace) tr.push_back(v.data());
    ex.run(c.count, in, out, tr, &sampler, transforms);
    for (size_t ch = 0; ch < trace.size(); ++ch)
      for (size_t lane = 0; lane < c.count; ++lane) {
        const float x = plain.trace[ch][lane];
        saw_nan |= std::isnan(x);
        saw_inf |= std::isinf(x);
        ASSERT_EQ(std::bit_cast<uint32_t>(trace[ch][lane]), std::bit_cast<uint32_t>(stats.apply(ch, x)))
            << "channel " << ch << " lane " << lane << " x " << x << " chunk " << chunk;
      }
  }
  EXPECT_TRUE(saw_nan);
  EXPECT_TRUE(saw_inf);
  Executor ex(c.program, {1, 64});
  EXPECT_THROW(ex.run(c.count, {}, {}, {}, &sampler, transforms), std::invalid_argument);
}

std::vector<std::string> shader_files() {
  std::vector<std::string> files;
  const std::filesystem::path root = SHADETRACE_SOURCE_DIR;
  for (const char* dir : {"shaders/conformance", "shaders"})
    for (const auto& e : std::filesystem::directory_iterator(root / dir))
      if (e.path().extension() == ".glsl") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

// For every compiled shader: each trace value agrees with eval_op on the executor's own
// operand values (exact ops bit for bit, the rest within their bound), outputs agree
// with the interpreter end to end wherever no approximation is amplified, and the
// result does not depend on threads or chunk size.
TEST(ExecutorShaderTest, ShadersAgreeWithTheInterpreter) {
  size_t compiled = 0;
  for (const std::string& file : shader_files()) {
    SCOPED_TRACE(file);
    CompileResult cr = compile_file(file);
    const bool conformance = file.find("/conformance/") != std::string::npos;
    if (!cr.ok()) {
      if (conformance) ADD_FAILURE() << cr.format_diagnostics();
      else std::printf("[ note ] %s does not compile yet; not run\n", file.c_str());
      continue;
    }
    ++compiled;
    Case c = shader_case(std::move(*cr.program), 16, 12);
    FormulaSampler sampler;
    Result r = run(c, {2, 64}, &sampler);
    EXPECT_TRUE(same_bits(r, run(c, {1, 100}, &sampler)));
    // Without trace planes only the outputs' dependencies run (and more is skipped).
    Result untraced = run(c, {2, 64}, &sampler, /*with_trace=*/false);
    untraced.trace = r.trace;
    EXPECT_TRUE(same_bits(r, untraced));

    const Program& p = c.program;
    const Graph& gr = p.graph;
    std::vector<int64_t> plane_of(gr.size(), -1);
    for (size_t t = 0; t < p.trace.size(); ++t)
      if (plane_of[p.trace[t]] < 0) plane_of[p.trace[t]] = static_cast<int64_t>(t);
    size_t local_checked = 0, local_failures = 0, close = 0;
    double max_diff = 0;
    for (size_t lane = 0; lane < c.count; ++lane) {
      std::vector<Value> ref = interpret_lane(c, lane);
      // Local: a node whose operands are all float/bool planes or constants.
      auto value = [&](NodeId id, Value* out) {
        const Node& n = gr[id];
        if (n.op == Op::Const) return *out = Value{n.imm}, true;
        if (plane_of[id] < 0 || n.type == Type::I32 || n.type == Type::U32) return false;
        float f = r.trace[static_cast<size_t>(plane_of[id])][lane];
        *out = n.type == Type::Bool ? Value::b(f != 0.0f) : Value::f(f);
        return true;
      };
      for (NodeId id = 0; id < gr.size(); ++id) {
        const Node& n = gr[id];
        Value got, a[3];
        if (n.op == Op::Const || n.op == Op::Input || n.op == Op::Texture || !value(id, &got)) continue;
        bool ok = true;
        for (int k = 0; k < n.num_args && ok; ++k) ok = value(n.arg(k), &a[k]);
        if (!ok) continue;
        Value want = eval_op(n.op, n.type, operand_type(gr, n), a[0], a[1], a[2]);
        if (n.type == Type::Bool) want = Value::b(want.as_b());
        const bool both_nan = n.type == Type::F32 && std::isnan(want.as_f()) && std::isnan(got.as_f());
        const bool good = is_approximate(n.op) ? ulp_distance(want.as_f(), got.as_f()) <= vm::ulp_bound_vs_libm(n.op)
                                               : (want.bits == got.bits || both_nan);
        ++local_checked;
        if (!good && local_failures++ < 5)
          ADD_FAILURE() << "node " << id << " " << op_name(n.op) << " lane " << lane << ": got " << got.as_f()
                        << " want " << want.as_f();
      }
      // End to end: fragColor.rgb against the interpreter.
      bool lane_close = true;
      for (size_t k = 0; k < 3; ++k) {
        float want = as_plane_value(gr[p.outputs[0].components[k]].type, ref[p.outputs[0].components[k]]);
        float got = r.outputs[k][lane];
        double d = std::isnan(want) && std::isnan(got) ? 0.0 : std::fabs(double(want) - double(got));
        if (!(d <= 2e-3)) lane_close = false;
        if (d > max_diff || std::isnan(d)) max_diff = std::isnan(d) ? INFINITY : d;
      }
      close += lane_close;
    }
    EXPECT_EQ(local_failures, 0u);
    EXPECT_GT(local_checked, c.count);
    // Without a sine hash to magnify last-bit differences, the renders agree (the bar of
    // the Mesa conformance test: 99% of pixels within 2e-3).
    std::ifstream source(file);
    const std::string text((std::istreambuf_iterator<char>(source)), std::istreambuf_iterator<char>());
    if (text.find("Sine-based hash: no") != std::string::npos) {
      EXPECT_GE(double(close), 0.99 * double(c.count));
    }
    std::printf("[ info ] %s: %zu nodes, %zu trace channels, %zu local checks, %.1f%% of pixels within 2e-3 of the "
                "interpreter (max diff %.3g)\n",
                std::filesystem::path(file).filename().c_str(), gr.size(), p.trace.size(), local_checked,
                100.0 * double(close) / double(c.count), max_diff);
  }
  EXPECT_GT(compiled, 0u);
}

}  // namespace
}  // namespace st
