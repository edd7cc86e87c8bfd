// The trace passes on small shaders compiled by the front end, where the expected trace
// is known by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "compiler/compile.h"
#include "compiler/interpreter.h"
#include "compiler/passes/loop_classes.h"
#include "compiler/passes/pipeline.h"
#include "compiler/trace_manifest.h"

namespace st {
namespace {

Program compile(const std::string& source) {
  CompileResult r = compile_source(source, "t.glsl");
  EXPECT_TRUE(r.ok()) << r.format_diagnostics();
  return r.ok() ? std::move(*r.program) : Program{};
}

// "variable:op" of every channel, e.g. "p.x:Add", "-:Sqrt".
std::vector<std::string> channels(const Program& p) {
  std::vector<std::string> out;
  for (const TraceChannel& c : trace_manifest(p)) out.push_back((c.variable.empty() ? "-" : c.variable) + ":" + c.op);
  return out;
}

Program after_passes(const std::string& source, TracePipelineOptions o) {
  Program p = compile(source);
  run_trace_passes(p, o);
  return p;
}

TracePipelineOptions only(std::vector<std::string> keep, std::string strategy = "full") {
  TracePipelineOptions o;
  o.strategy = std::move(strategy);
  for (const std::string& name : trace_pass_names())
    if (std::find(keep.begin(), keep.end(), name) == keep.end() && name != "order") o.disabled_passes.push_back(name);
  return o;
}

using Strings = std::vector<std::string>;

TEST(PassesShadersTest, ConstantsAloneDropsUniformOnlyValues) {
  const std::string src = R"(
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float k = sin(iTime);
  float v = fragCoord.x * k;
  fragColor = vec4(v, v, v, 1.0);
})";
  EXPECT_EQ(channels(after_passes(src, only({}))), (Strings{"fragCoord.x:Input", "iTime:Input", "k:Sin", "v:Mul"}));
  EXPECT_EQ(channels(after_passes(src, only({"constants"}))), (Strings{"fragCoord.x:Input", "v:Mul"}));
}

TEST(PassesShadersTest, DuplicatesAloneMergesSwappedOperands) {
  const std::string src = R"(
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float a = fragCoord.x * fragCoord.y;
  float b = fragCoord.y * fragCoord.x;
  fragColor = vec4(sin(a), cos(b), 0.0, 1.0);
})";
  EXPECT_EQ(channels(after_passes(src, only({}))).size(), 6u);
  EXPECT_EQ(channels(after_passes(src, only({"duplicates"}))),
            (Strings{"fragCoord.x:Input", "fragCoord.y:Input", "a:Mul", "fragColor.x:Sin", "fragColor.y:Cos"}));
}

TEST(PassesShadersTest, AffineAloneKeepsOnlyTheRootOfAChain) {
  const std::string src = R"(
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float a = fragCoord.x * 2.0 + 3.0;
  float b = sin(a);
  float c = 1.0 - b;
  fragColor = vec4(c, c, c, 1.0);
})";
  EXPECT_EQ(channels(after_passes(src, only({"affine"}))), (Strings{"fragCoord.x:Input", "b:Sin"}));
}

TEST(PassesShadersTest, BlackBoxAloneKeepsOnlyReturnValues) {
  const std::string src = R"(
#pragma shadetrace blackbox shade
float shade(vec2 q) { float s = sin(q.x) * cos(q.y); return s * s + length(q); }
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float l = length(fragCoord);
  float s = shade(fragCoord);
  fragColor = vec4(l, s, 0.0, 1.0);
})";
  const Program all = after_passes(src, only({}));
  const Program p = after_passes(src, only({"blackbox"}));
  EXPECT_GT(all.trace.size(), p.trace.size() + 6);
  // The two inputs, length's return, shade's return; length inside shade stays hidden.
  const Strings c = channels(p);
  ASSERT_EQ(c.size(), 4u) << ::testing::PrintToString(c);
  EXPECT_EQ(c[0], "fragCoord.x:Input");
  EXPECT_EQ(c[1], "fragCoord.y:Input");
  EXPECT_EQ(c[2], "l:Sqrt");
}

const char* kRayMarch = R"(
in vec3 rayOrigin;
in vec3 rayDir;
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float t = 0.0;
  PRAGMA
  for (int i = 0; i < 8; i++) {
    vec3 p = rayOrigin + rayDir * t;
    float d = length(p) - 1.0;
    if (d < 0.001) break;
    UPDATE
  }
  fragColor = vec4(t, t, t, 1.0);
})";

std::string ray_march(const std::string& update, const std::string& pragma = "") {
  std::string s = kRayMarch;
  s.replace(s.find("UPDATE"), 6, update);
  s.replace(s.find("PRAGMA"), 6, pragma);
  return s;
}

bool only_iteration(const Program& p, int loop, int iteration) {
  for (const TraceChannel& c : trace_manifest(p))
    if (c.loop == loop && c.iteration != iteration) return false;
  return true;
}

TEST(PassesShadersTest, RayMarchIsIterativeAndOnlyTheLastIterationIsTraced) {
  const Program p = after_passes(ray_march("t += d;"), only({"blackbox", "affine", "loop_classes"}));
  ASSERT_EQ(p.loops.size(), 1u);
  EXPECT_EQ(p.loops[0].trace_class, LoopClassOverride::Iterative);
  EXPECT_TRUE(only_iteration(p, 0, 7));
  // By hand: the 6 inputs, then one evaluation of the body at the final state: rayDir*t (3),
  // p (3), length's return, the break test and masks (5), t's update and its select.
  // Temporaries are named after the variable their statement assigns (p = ro + rd*t).
  EXPECT_EQ(channels(p), (Strings{"rayOrigin.x:Input", "rayOrigin.y:Input", "rayOrigin.z:Input", "rayDir.x:Input",
                                  "rayDir.y:Input", "rayDir.z:Input", "p:Mul", "p:Mul", "p:Mul", "p.x:Add", "p.y:Add",
                                  "p.z:Add", "d:Sqrt", "-:Lt", "-:And", "-:Or", "-:Not", "-:And", "t:Add", "t:Select"}));
  for (const TraceChannel& c : trace_manifest(p)) EXPECT_EQ(c.loop_class, c.loop == 0 ? "iterative" : "");
}

TEST(PassesShadersTest, CommutedAndMaskedUpdatesAreIterativeToo) {
  for (const char* update : {"t = d + t;", "t = t - (-d);", "if (d > 0.5) t += d; else t += 0.5 * d;",
                             "t = d > 0.2 ? t + d : t;", "t += d; t += 0.01;"}) {
    Program p = compile(ray_march(update));
    const LoopClassification c = classify_loop(p, 0);
    EXPECT_EQ(c.loop_class, LoopClassOverride::Iterative) << update;
    EXPECT_EQ(c.variables.at(0), LoopVariableKind::Additive) << update;
  }
}

TEST(PassesShadersTest, MarchWithFlagsAndParametricVariablesIsIterative) {
  // Venice-style: h is an unmasked function of t (parametric), go = go && f(h, t),
  // shadow-style res = min(res, f(t)); all output variables qualify.
  const std::string src = R"(
in vec3 rayOrigin;
in vec3 rayDir;
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float t = 0.0;
  float h = 0.02;
  float res = 1.0;
  bool go = true;
  for (int i = 0; i < 6; i++) {
    go = go && abs(h) >= 0.01 && t <= 100.0;
    t += go ? h : 0.0;
    h = 0.9 * (length(rayOrigin + t * rayDir) - 1.0);
    res = min(res, 8.0 * h / max(t, 0.01));
  }
  fragColor = vec4(t, h, res, go ? 1.0 : 0.0);
})";
  Program p = compile(src);
  const LoopClassification c = classify_loop(p, 0);
  EXPECT_EQ(c.loop_class, LoopClassOverride::Iterative);
  ASSERT_EQ(p.loops[0].carried.size(), 4u);
  for (size_t v = 0; v < 4; ++v) {
    const std::string& name = p.loops[0].carried[v].name;
    EXPECT_EQ(c.variables[v], name == "t" ? LoopVariableKind::Additive : LoopVariableKind::Dependent) << name;
  }
  // res = min(res, f(res)) reads its own history inside f: not of the dependent form.
  std::string own = src;
  own.replace(own.find("8.0 * h"), 7, "8.0 * res");
  Program q = compile(own);
  EXPECT_EQ(classify_loop(q, 0).loop_class, LoopClassOverride::Plain);
}

TEST(PassesShadersTest, MandelbrotIterationIsPlain) {
  const std::string src = R"(
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 c = fragCoord / 400.0 - 1.0;
  vec2 z = vec2(0.0);
  for (int i = 0; i < 6; i++) {
    if (dot(z, z) > 4.0) break;
    z = vec2(z.x * z.x - z.y * z.y, 2.0 * z.x * z.y) + c;
  }
  fragColor = vec4(z, 0.0, 1.0);
})";
  Program p = compile(src);
  const LoopClassification c = classify_loop(p, 0);
  EXPECT_EQ(c.loop_class, LoopClassOverride::Plain);
  run_trace_passes(p, only({"constants", "blackbox", "affine", "loop_classes"}));
  EXPECT_EQ(p.loops[0].trace_class, LoopClassOverride::Plain);
  std::vector<bool> seen(6, false);
  for (const TraceChannel& ch : trace_manifest(p))
    if (ch.loop == 0) seen[static_cast<size_t>(ch.iteration)] = true;
  for (int i = 1; i < 6; ++i) EXPECT_TRUE(seen[static_cast<size_t>(i)]) << i;  // (iteration 0 is affine in c)
}

TEST(PassesShadersTest, PragmaOverridesTheLoopClass) {
  Program plain = compile(ray_march("t += d;", "#pragma shadetrace loop_class plain"));
  EXPECT_EQ(classify_loop(plain, 0).loop_class, LoopClassOverride::Plain);
  run_trace_passes(plain, only({"loop_classes"}));
  EXPECT_FALSE(only_iteration(plain, 0, 7));

  const std::string mandel = R"(
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 z = fragCoord / 400.0;
  #pragma shadetrace loop_class iterative
  for (int i = 0; i < 5; i++) z = vec2(z.x * z.x - z.y * z.y, 2.0 * z.x * z.y) + 0.3;
  fragColor = vec4(z, 0.0, 1.0);
})";
  Program it = compile(mandel);
  run_trace_passes(it, only({"loop_classes"}));
  EXPECT_EQ(it.loops[0].trace_class, LoopClassOverride::Iterative);
  EXPECT_TRUE(only_iteration(it, 0, 4));
}

TEST(PassesShadersTest, EveryStrategyHitsItsTargetOnAShader) {
  const std::string src = R"(
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 c = fragCoord / 400.0 - 1.0;
  vec2 z = c;
  float n = 0.0;
  #pragma shadetrace loop_class plain
  for (int i = 0; i < 40; i++) {
    z = vec2(z.x * z.x - z.y * z.y, 2.0 * z.x * z.y) + c;
    n += sin(z.x) * cos(z.y);
  }
  fragColor = vec4(z, n, 1.0);
})";
  const size_t full = after_passes(src, only({"constants", "duplicates", "blackbox", "affine", "loop_classes"})).trace.size();
  ASSERT_GT(full, 200u);
  // Loop strategies first reduce the loop, then subsample uniformly when still too long:
  // ask for 60% of what the loop rule alone leaves.
  for (const char* strategy : {"uniform", "loop", "loop:2", "first", "last", "first_last", "mean_var", "cluster"}) {
    TracePipelineOptions o;
    o.strategy = strategy;
    o.target = 1000000;
    const size_t natural = after_passes(src, o).trace.size();
    EXPECT_LE(natural, full) << strategy;
    o.target = std::max(2, static_cast<int>(0.6 * static_cast<double>(std::min<size_t>(natural, 200))));
    const size_t n = after_passes(src, o).trace.size();
    EXPECT_LE(std::abs(static_cast<double>(n) - o.target), std::max(1.0, 0.05 * o.target))
        << strategy << " gave " << n << " for target " << o.target;
  }
  TracePipelineOptions o;
  o.target = 150;
  const size_t n = after_passes(src, o).trace.size();
  EXPECT_LE(std::abs(static_cast<double>(n) - 150.0), 0.05 * 150) << n;
}

TEST(PassesShadersTest, EmulationZerosExactlyWhereTheBranchWasNotTaken) {
  const std::string src = R"(
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float v;
  if (fragCoord.x < 100.0) {
    v = sin(fragCoord.y);
  } else {
    v = cos(fragCoord.y);
  }
  fragColor = vec4(v, v, v, 1.0);
})";
  TracePipelineOptions o;
  o.strategy = "full";
  o.emulate_branches = true;
  TracePipelineOptions full_options;
  full_options.strategy = "full";
  const Program plain = after_passes(src, full_options);
  const Program p = after_passes(src, o);
  ASSERT_EQ(p.trace.size(), plain.trace.size());
  const int x = p.find_input("fragCoord", 0), y = p.find_input("fragCoord", 1);
  ASSERT_GE(x, 0);
  ASSERT_GE(y, 0);
  for (float fx : {20.0f, 99.5f, 100.0f, 300.0f}) {
    std::vector<Value> in(p.inputs.size());
    in[static_cast<size_t>(x)] = Value::f(fx);
    in[static_cast<size_t>(y)] = Value::f(0.7f);
    const std::vector<Value> a = interpret(p.graph, in), b = interpret(plain.graph, in);
    for (size_t i = 0; i < p.trace.size(); ++i) {
      const std::string var = plain.graph.name_of(plain.trace[i]);
      const Op op = plain.graph[plain.trace[i]].op;
      const float emulated = a[p.trace[i]].as_f(), original = b[plain.trace[i]].as_f();
      if (op == Op::Sin) EXPECT_EQ(emulated, fx < 100 ? std::sin(0.7f) : 0.0f) << fx;
      else if (op == Op::Cos) EXPECT_EQ(emulated, fx < 100 ? 0.0f : std::cos(0.7f)) << fx;
      else EXPECT_EQ(a[p.trace[i]].bits, b[plain.trace[i]].bits) << var << " " << original;
    }
  }
}

}  // namespace
}  // namespace st
