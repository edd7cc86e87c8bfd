// Structural properties of lowered programs: the contract the executor and the trace
// passes rely on (guards, loops, black boxes, inputs, names and locations, DCE).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>

#include "compiler/graph_text.h"
#include "tests/compiler/compile_helpers.h"

namespace st::test {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> shader_files() {
  std::vector<fs::path> files;
  for (const char* dir : {"shaders", "shaders/conformance", "tests/compiler/golden"}) {
    fs::path d = fs::path(SHADETRACE_SOURCE_DIR) / dir;
    if (!fs::is_directory(d)) continue;
    for (const auto& e : fs::directory_iterator(d))
      if (e.path().extension() == ".glsl") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<Value> random_inputs(const Program& p, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<Value> in(p.inputs.size());
  for (size_t i = 0; i < p.inputs.size(); ++i) {
    const InputSlot& s = p.inputs[i];
    float v = u(rng);
    if (s.name == "fragCoord") v = 480.0f + 400.0f * v;
    if (s.name == "iResolution") v = s.component == 0 ? 960.0f : s.component == 1 ? 640.0f : 1.0f;
    if (s.name == "hitMask") v = v > 0 ? 1.0f : 0.0f;
    in[i] = s.type == Type::F32 ? Value::f(v) : Value::i(int(v * 10));
  }
  return in;
}

// Evaluates the graph like an executor that skips every node whose guard is false: such
// nodes get garbage. The outputs must not change.
std::vector<Value> interpret_skipping_guarded(const Graph& g, const std::vector<Value>& inputs, std::mt19937& rng) {
  std::vector<Value> v(g.size());
  for (NodeId id = 0; id < g.size(); ++id) {
    const Node& n = g[id];
    if (n.guard != kNoNode && !v[n.guard].as_b()) {
      v[id] = n.type == Type::F32 ? Value::f(std::nanf("")) : n.type == Type::Bool ? Value::b(rng() & 1) : Value::u(rng());
      continue;
    }
    switch (n.op) {
      case Op::Const: v[id] = Value{n.imm}; break;
      case Op::Input: v[id] = inputs[n.imm]; break;
      case Op::Texture: v[id] = Value::f(0.0f); break;
      default:
        v[id] = eval_op(n.op, n.type, operand_type(g, n), n.num_args > 0 ? v[n.arg(0)] : Value{},
                        n.num_args > 1 ? v[n.arg(1)] : Value{}, n.num_args > 2 ? v[n.arg(2)] : Value{});
    }
  }
  return v;
}

TEST(Lowering, GuardsAreSoundForEveryShader) {
  std::mt19937 rng(42);
  for (const fs::path& f : shader_files()) {
    CompileResult r = compile_file(f.string());
    ASSERT_TRUE(r.ok()) << r.format_diagnostics();
    const Program& p = *r.program;
    size_t guarded = 0;
    for (const Node& n : p.graph.nodes) guarded += n.guard != kNoNode;
    for (int trial = 0; trial < 6; ++trial) {
      std::vector<Value> in = random_inputs(p, rng);
      std::vector<Value> full = interpret(p.graph, in);
      std::vector<Value> skipped = interpret_skipping_guarded(p.graph, in, rng);
      for (const Output& o : p.outputs)
        for (NodeId c : o.components)
          ASSERT_EQ(full[c].bits, skipped[c].bits) << f << " output " << o.name << " differs when guarded nodes are skipped";
    }
    if (f.filename() == "if_else.glsl") {
      EXPECT_GT(guarded, 0u);
    }
  }
}

TEST(Lowering, GraphIsTopologicalDeduplicatedAndLive) {
  for (const fs::path& f : shader_files()) {
    CompileResult r = compile_file(f.string());
    ASSERT_TRUE(r.ok()) << r.format_diagnostics();
    const Program& p = *r.program;
    const Graph& g = p.graph;
    std::set<std::tuple<int, int, uint32_t, NodeId, NodeId, NodeId>> seen;
    std::vector<char> used(g.size(), 0);
    for (NodeId id = 0; id < g.size(); ++id) {
      const Node& n = g[id];
      ASSERT_EQ(n.num_args, op_arity(n.op));
      for (int i = 0; i < n.num_args; ++i) {
        ASSERT_LT(n.arg(i), id);
        used[n.arg(i)] = 1;
      }
      if (n.guard != kNoNode) {
        ASSERT_LT(n.guard, id);  // computed before the node it guards
        EXPECT_EQ(g[n.guard].type, Type::Bool);
        used[n.guard] = 1;
      }
      EXPECT_TRUE(seen.insert({int(n.op), int(n.type), n.imm, n.args[0], n.args[1], n.args[2]}).second)
          << f << ": duplicate node " << node_to_text(g, id);
      if (n.op == Op::Input) {
        ASSERT_LT(n.imm, p.inputs.size());
      }
      if (n.loop.loop >= 0) {
        ASSERT_LT(size_t(n.loop.loop), p.loops.size());
      }
      if (n.blackbox >= 0) {
        ASSERT_LT(size_t(n.blackbox), p.blackbox_calls.size());
      }
    }
    for (const Output& o : p.outputs)
      for (NodeId c : o.components) used[c] = 1;
    for (const LoopInfo& l : p.loops)
      for (NodeId a : l.active)
        if (a != kNoNode) used[a] = 1;
    for (NodeId id = 0; id < g.size(); ++id) EXPECT_TRUE(used[id]) << f << ": dead node " << node_to_text(g, id);
    // Every input slot is read; the trace lists the non-constant nodes in order.
    std::vector<char> read(p.inputs.size(), 0);
    for (const Node& n : g.nodes)
      if (n.op == Op::Input) read[n.imm] = 1;
    for (size_t i = 0; i < read.size(); ++i) EXPECT_TRUE(read[i]) << f << ": unread input " << p.inputs[i].name;
    for (size_t i = 1; i < p.trace.size(); ++i) ASSERT_LT(p.trace[i - 1], p.trace[i]);
    for (NodeId t : p.trace) EXPECT_NE(g[t].op, Op::Const);
    ASSERT_EQ(p.outputs[0].name, "fragColor");
    ASSERT_EQ(p.outputs[0].components.size(), 4u);
  }
}

TEST(Lowering, LoopInfoRecordsMasksAndCarriedValues) {
  Program p = compile_ok(shader("float t = 0.0; float unused_after = 0.0;\n"
                                "for (int i = 0; i < 4; i++) { float d = fragCoord.x - t; if (d < 0.01) break; t += d * 0.5; unused_after += d; }\n"
                                "fragColor = vec4(t);"));
  ASSERT_EQ(p.loops.size(), 1u);
  const LoopInfo& l = p.loops[0];
  EXPECT_EQ(l.iterations, 4);
  ASSERT_EQ(l.active.size(), 4u);
  EXPECT_EQ(l.active[0], kNoNode);  // everybody enters the first iteration
  for (int i = 1; i < 4; ++i) ASSERT_NE(l.active[size_t(i)], kNoNode);
  const CarriedValue* t = nullptr;
  for (const CarriedValue& cv : l.carried)
    if (cv.name == "t") t = &cv;
  ASSERT_NE(t, nullptr);
  EXPECT_TRUE(t->used_after_loop);
  ASSERT_EQ(t->after.size(), 4u);
  EXPECT_EQ(t->after.back(), p.outputs[0].components[0]);
  // Values of t after each iteration, checked by hand for fragCoord.x = 1: t halves the gap.
  std::vector<Value> v = interpret(p.graph, input_vector(p, {{"fragCoord", {1.0f, 0.0f}}}));
  float expect = 0.0f;
  for (int i = 0; i < 4; ++i) {
    expect += (1.0f - expect) * 0.5f;
    EXPECT_FLOAT_EQ(v[t->after[size_t(i)]].as_f(), expect);
  }
  for (NodeId id = 0; id < p.graph.size(); ++id)
    if (p.graph.name_of(id) == "t" && p.graph[id].op != Op::Const) {
      EXPECT_EQ(p.graph[id].loop.loop, 0);
    }
}

TEST(Lowering, NestedLoopsInlinedTwiceAreSeparateInstances) {
  Program p = compile_ok("float f(float x) { float s = 0.0; for (int i = 0; i < 3; i++) for (int j = 0; j < 2; j++) s += x * float(i + j); return s; }\n" +
                         shader("fragColor = vec4(f(fragCoord.x), f(fragCoord.y), 0.0, 1.0);"));
  // Two calls, each an outer loop with three inner instances.
  ASSERT_EQ(p.loops.size(), 8u);
  int outer = 0;
  for (const LoopInfo& l : p.loops) {
    if (l.parent < 0) {
      ++outer;
      EXPECT_EQ(l.iterations, 3);
    } else {
      EXPECT_EQ(l.iterations, 2);
      EXPECT_EQ(p.loops[size_t(l.parent)].parent, -1);
    }
  }
  EXPECT_EQ(outer, 2);
  expect_near_vec(run_output(p, {{"fragCoord", {2.0f, 3.0f}}}), {2.0f * 9, 3.0f * 9, 0, 1});
}

TEST(Lowering, BlackBoxCallsCoverBuiltinsAndPragmaFunctions) {
  Program p = compile_ok("#pragma shadetrace blackbox noise\nfloat noise(vec2 p) { return fract(sin(dot(p, vec2(12.9898, 78.233))) * 43758.5453); }\n" +
                         shader("float n = noise(fragCoord); float l = length(fragCoord); fragColor = vec4(n, l, 0.0, 1.0);"));
  std::set<std::string> fns;
  for (const BlackBoxCall& b : p.blackbox_calls) fns.insert(b.function);
  EXPECT_TRUE(fns.count("noise"));
  EXPECT_TRUE(fns.count("length"));
  // The dot inside noise belongs to noise's call (no nested black boxes).
  EXPECT_FALSE(fns.count("dot"));
  for (size_t b = 0; b < p.blackbox_calls.size(); ++b) {
    const BlackBoxCall& call = p.blackbox_calls[b];
    ASSERT_EQ(call.returns.size(), 1u);
    EXPECT_EQ(p.graph[call.returns[0]].blackbox, int(b));
  }
  EXPECT_EQ(p.outputs[0].components[0], p.blackbox_calls[0].returns[0]);
}

TEST(Lowering, NamesAndLocationsPointAtTheSource) {
  Program p = compile_ok("void mainImage(out vec4 fragColor, in vec2 fragCoord) {\n"
                         "  vec3 col = vec3(fragCoord * 2.0, 1.0);\n"
                         "  fragColor = vec4(col, 1.0);\n}\n");
  NodeId x = p.outputs[0].components[0];
  EXPECT_EQ(p.graph.name_of(x), "col.x");
  EXPECT_EQ(p.graph[x].loc.line, 2u);
  EXPECT_EQ(p.graph[x].loc.col, 29u);  // the `*`
  EXPECT_EQ(p.graph.name_of(p.outputs[0].components[1]), "col.y");
  EXPECT_EQ(p.graph.files.at(0), "test.glsl");
}

TEST(Lowering, UnusedCodeIsRemovedAndUnusedFunctionsStillChecked) {
  Program p = compile_ok("float unused(float x) { return x * 3.0; }\n" +
                         shader("float dead = sin(fragCoord.x); fragColor = vec4(iTime);"));
  for (const Node& n : p.graph.nodes) EXPECT_NE(n.op, Op::Sin);
  ASSERT_EQ(p.inputs.size(), 1u);
  EXPECT_EQ(p.inputs[0].name, "iTime");
  EXPECT_NE(diagnostics_of("float unused(float x) { return x * 3; }\n" + shader("fragColor = vec4(1.0);")).find("'*'"),
            std::string::npos);
}

TEST(Lowering, UnusedFunctionWithParameterBoundLoopIsNotAnError) {
  compile_ok("float fbm(vec2 p, int octaves) { float s = 0.0; for (int i = 0; i < octaves; i++) s += sin(p.x * float(i)); return s; }\n" +
             shader("fragColor = vec4(1.0);"));
  // Called with a constant, the same loop unrolls.
  Program p = compile_ok("float fbm(vec2 p, int octaves) { float s = 0.0; for (int i = 0; i < octaves; i++) s += p.x; return s; }\n" +
                         shader("fragColor = vec4(fbm(fragCoord, 3));"));
  expect_near_vec(run_output(p, {{"fragCoord", {2.0f, 0.0f}}}), {6, 6, 6, 6});
}

TEST(Lowering, DotExportListsEveryNodeAndEdge) {
  Program p = compile_ok(shader("fragColor = vec4(fragCoord.x + fragCoord.y);"));
  std::string dot = graph_to_dot(p);
  EXPECT_EQ(dot.rfind("digraph shader {", 0), 0u);
  EXPECT_NE(dot.find("n0 -> n2;"), std::string::npos);
  EXPECT_NE(dot.find("n1 -> n2;"), std::string::npos);
  EXPECT_NE(dot.find("out_fragColor_0"), std::string::npos);
  EXPECT_EQ(dot.back(), '\n');
}

TEST(Lowering, DefinesFromOptions) {
  CompileOptions options;
  options.defines = {{"STEPS", "3"}, {"USE_RED", ""}};
  Program p = compile_ok(shader("float s = 0.0; for (int i = 0; i < STEPS; i++) s += 1.0;\n"
                                "#ifdef USE_RED\nfragColor = vec4(s, 0.0, 0.0, 1.0);\n#else\nfragColor = vec4(0.0);\n#endif"),
                         options);
  expect_near_vec(run_output(p, {}), {3, 0, 0, 1});
}

}  // namespace
}  // namespace st::test
