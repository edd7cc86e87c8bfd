// Loop classification (paper Appendix A) on hand-built unrolled loops.
#include <gtest/gtest.h>

#include "compiler/compile.h"
#include "compiler/passes/loop_classes.h"
#include "compiler/trace_manifest.h"
#include "tests/compiler/passes_fixture.h"

namespace st {
namespace {

using testing::TestProgram;

enum class UpdateForm { Plain, Commuted, MaskInverted, Subtract, Unmasked };

struct RayMarch {
  int loop = -1;
  NodeId t_final = kNoNode;
};

// float t = 0; bool hit = false;
// for (i < n) { p = ro + rd*t; d = abs(p) - 1; if (d < 0.001) break; t += d; hit = t < far; }
// fragColor = hit ? t : 0
RayMarch build_ray_march(TestProgram& t, int n, UpdateForm form, bool with_hit = true) {
  const NodeId ro = t.input("rayOrigin", 2, InputKind::PerPixel);
  const NodeId rd = t.input("rayDir", 2, InputKind::PerPixel);
  const NodeId far = t.input("hitDistance", 0, InputKind::PerPixel);
  RayMarch m;
  m.loop = t.begin_loop(n);
  CarriedValue tv{"t", t.c(0), {}, true};
  CarriedValue hv{"hit", t.b.constant_bool(false), {}, true};
  NodeId t_prev = tv.before, hit_prev = hv.before, active = t.b.constant_bool(true);
  for (int i = 0; i < n; ++i) {
    t.in_loop(m.loop, i);
    t.at(10, "p");
    const NodeId p = t.add(ro, t.mul(rd, t_prev));
    t.at(11, "d");
    const NodeId d = t.sub(t.op(Op::Abs, {p}), t.c(1));
    t.at(12, "");
    active = t.op(Op::And, {active, t.op(Op::Ge, {d, t.c(0.001f)}, Type::Bool)}, Type::Bool);
    t.program.loops[static_cast<size_t>(m.loop)].active.push_back(active);
    t.at(13, "t");
    NodeId t_new = kNoNode;
    switch (form) {
      case UpdateForm::Plain: t_new = t.select(active, t.add(t_prev, d), t_prev); break;
      case UpdateForm::Commuted: t_new = t.select(active, t.add(d, t_prev), t_prev); break;
      case UpdateForm::MaskInverted:
        t_new = t.select(t.op(Op::Not, {active}, Type::Bool), t_prev, t.add(t_prev, d));
        break;
      case UpdateForm::Subtract: t_new = t.select(active, t.sub(t_prev, t.op(Op::Neg, {d})), t_prev); break;
      case UpdateForm::Unmasked: t_new = t.add(t_prev, d); break;
    }
    tv.after.push_back(t_new);
    if (with_hit) {
      t.at(14, "hit");
      // dependent: select(cond, hit_prev, f(t_n, C)) with C = far computed outside
      const NodeId h = t.select(t.op(Op::Not, {active}, Type::Bool), hit_prev, t.lt(t_new, far));
      hv.after.push_back(h);
      hit_prev = h;
    }
    t_prev = t_new;
  }
  t.out_of_loop();
  t.program.loops[static_cast<size_t>(m.loop)].carried.push_back(tv);
  if (with_hit) t.program.loops[static_cast<size_t>(m.loop)].carried.push_back(hv);
  m.t_final = t_prev;
  t.at(20, "col");
  const NodeId col = with_hit ? t.select(hit_prev, t_prev, t.c(0)) : t_prev;
  t.output("fragColor", {col, col, col, t.c(1)});
  t.trace_reachable();
  return m;
}

// vec2 z = 0; float n = 0; for (i < iters) { z = z*z + c; if (dot(z,z) > 4) break; n += 1; }
// fragColor = vec4(z, n, 1) (or only n)
int build_mandelbrot(TestProgram& t, int iters, bool z_used_after = true) {
  const NodeId cx = t.mul(t.frag_x(), t.c(0.01f)), cy = t.mul(t.frag_y(), t.c(0.01f));
  const int loop = t.begin_loop(iters);
  CarriedValue zx{"z.x", t.c(0), {}, z_used_after}, zy{"z.y", t.c(0), {}, z_used_after}, n{"n", t.c(0), {}, true};
  NodeId px = zx.before, py = zy.before, pn = n.before, active = t.b.constant_bool(true);
  for (int i = 0; i < iters; ++i) {
    t.in_loop(loop, i);
    t.at(30, "z.x");
    const NodeId x2 = t.add(t.sub(t.mul(px, px), t.mul(py, py)), cx);
    t.at(30, "z.y");
    const NodeId y2 = t.add(t.mul(t.mul(t.c(2), px), py), cy);
    const NodeId nx = t.select(active, x2, px), ny = t.select(active, y2, py);
    t.at(31, "");
    active = t.op(Op::And, {active, t.op(Op::Le, {t.add(t.mul(nx, nx), t.mul(ny, ny)), t.c(4)}, Type::Bool)}, Type::Bool);
    t.at(32, "n");
    const NodeId nn = t.select(active, t.add(pn, t.c(1)), pn);
    zx.after.push_back(nx), zy.after.push_back(ny), n.after.push_back(nn);
    px = nx, py = ny, pn = nn;
  }
  t.out_of_loop();
  t.program.loops[static_cast<size_t>(loop)].carried = {zx, zy, n};
  if (z_used_after) t.output("fragColor", {px, py, pn, t.c(1)});
  else t.output("fragColor", {pn, pn, pn, t.c(1)});
  t.trace_reachable();
  return loop;
}

bool only_last_iteration_traced(const Program& p, int loop) {
  for (NodeId id : p.trace) {
    const LoopContext c = p.graph[id].loop;
    if (c.loop == loop && c.iteration != p.loops[static_cast<size_t>(loop)].iterations - 1) return false;
  }
  return true;
}

size_t traced_in_loop(const Program& p, int loop) {
  size_t n = 0;
  for (NodeId id : p.trace) n += p.graph[id].loop.loop == loop;
  return n;
}

TEST(PassesLoopClassesTest, RayMarchIsIterativeAndKeepsOnlyTheLastIteration) {
  TestProgram t;
  const RayMarch m = build_ray_march(t, 8, UpdateForm::Plain);
  const LoopClassification c = classify_loop(t.program, m.loop);
  EXPECT_EQ(c.loop_class, LoopClassOverride::Iterative);
  ASSERT_EQ(c.variables.size(), 2u);
  EXPECT_EQ(c.variables[0], LoopVariableKind::Additive);
  EXPECT_EQ(c.variables[1], LoopVariableKind::Dependent);

  const size_t per_iteration = traced_in_loop(t.program, m.loop) / 8;
  const PassOutcome r = classify_loops(t.program);
  EXPECT_EQ(r.removed, 7 * per_iteration);
  EXPECT_TRUE(only_last_iteration_traced(t.program, m.loop));
  EXPECT_EQ(traced_in_loop(t.program, m.loop), per_iteration);
  EXPECT_TRUE(t.traced(m.t_final));
  EXPECT_EQ(t.program.loops[0].trace_class, LoopClassOverride::Iterative);
  // The manifest reports the class of each channel's loop.
  for (const TraceChannel& ch : trace_manifest(t.program))
    EXPECT_EQ(ch.loop_class, ch.loop >= 0 ? "iterative" : "") << ch.index;
}

TEST(PassesLoopClassesTest, EquivalentFormsOfTheAdditiveUpdateMatch) {
  for (UpdateForm form : {UpdateForm::Commuted, UpdateForm::MaskInverted, UpdateForm::Subtract, UpdateForm::Unmasked}) {
    TestProgram t;
    const RayMarch m = build_ray_march(t, 5, form);
    const LoopClassification c = classify_loop(t.program, m.loop);
    EXPECT_EQ(c.loop_class, LoopClassOverride::Iterative) << static_cast<int>(form);
    EXPECT_EQ(c.variables[0], LoopVariableKind::Additive) << static_cast<int>(form);
  }
}

TEST(PassesLoopClassesTest, MandelbrotIterationIsPlainAndKeepsEveryIteration) {
  TestProgram t;
  const int loop = build_mandelbrot(t, 10);
  const LoopClassification c = classify_loop(t.program, loop);
  EXPECT_EQ(c.loop_class, LoopClassOverride::Plain);
  EXPECT_EQ(c.variables[0], LoopVariableKind::Other);      // z.x = z.x² − z.y² + c.x
  EXPECT_EQ(c.variables[1], LoopVariableKind::Other);
  EXPECT_EQ(c.variables[2], LoopVariableKind::Additive);   // n += 1 under the escape mask
  const size_t before = t.program.trace.size();
  EXPECT_EQ(classify_loops(t.program).removed, 0u);
  EXPECT_EQ(t.program.trace.size(), before);
  EXPECT_EQ(t.program.loops[0].trace_class, LoopClassOverride::Plain);
}

TEST(PassesLoopClassesTest, OnlyOutputVariablesDecide) {
  // With only the counter read after the loop, the rules of Appendix A call it iterative.
  TestProgram t;
  const int loop = build_mandelbrot(t, 6, /*z_used_after=*/false);
  EXPECT_EQ(classify_loop(t.program, loop).loop_class, LoopClassOverride::Iterative);
}

// Definition 3 from source: a value read later in the last iteration (err = d / t after d's
// update) is not read after the loop, so d is not an output variable; t, read after the
// loop, is.
TEST(PassesLoopClassesTest, AReadInTheLastIterationIsNotAReadAfterTheLoop) {
  const char* source = R"(
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float t = 0.0, d = 1.0, err = 1.0;
  for (int i = 0; i < 8; i++) {
    d = length(vec2(fragCoord.x, t)) - 1.0;
    err = d / (t + 1.0);
    t = err > 0.01 ? t + d : t;
  }
  fragColor = vec4(t);
}
)";
  const CompileResult r = compile_source(source, "t.glsl");
  ASSERT_TRUE(r.ok()) << r.format_diagnostics();
  ASSERT_EQ(r.program->loops.size(), 1u);
  for (const CarriedValue& v : r.program->loops[0].carried)
    EXPECT_EQ(v.used_after_loop, v.name == "t") << v.name;
  EXPECT_EQ(classify_loop(*r.program, 0).detected, LoopClassOverride::Iterative);
}

// The suite's relaxed sphere tracer (paper Appendix A's motivating case): its rules alone,
// without the pragma the shader carries, call it iterative.
TEST(PassesLoopClassesTest, MandelbulbsRayMarchIsDetectedWithoutItsPragma) {
  const CompileResult r = compile_file(std::string(SHADETRACE_SOURCE_DIR) + "/shaders/mandelbulb.glsl");
  ASSERT_TRUE(r.ok()) << r.format_diagnostics();
  int marches = 0;
  for (size_t l = 0; l < r.program->loops.size(); ++l)
    if (r.program->loops[l].iterations == 48) {
      ++marches;
      EXPECT_EQ(classify_loop(*r.program, int(l)).detected, LoopClassOverride::Iterative);
    }
  EXPECT_EQ(marches, 1);
}

TEST(PassesLoopClassesTest, DependentVariableMustNotReadItsOwnHistoryInsideF) {
  // glow_n = select(c, glow_{n-1} * 0.5 + t_n, glow_{n-1}): f reads glow_{n-1}, so not of
  // the dependent form and the loop is plain. hit_n = hit_{n-1} || t_n < far is, though
  // (= select(hit_{n-1}, hit_{n-1}, t_n < far)).
  auto build = [](TestProgram& t, bool glow) {
    const RayMarch m = build_ray_march(t, 4, UpdateForm::Plain, /*with_hit=*/false);
    LoopInfo& loop = t.program.loops[static_cast<size_t>(m.loop)];
    const NodeId far = t.input("hitDistance", 0, InputKind::PerPixel);
    CarriedValue v{glow ? "glow" : "hit", glow ? t.c(0) : t.b.constant_bool(false), {}, true};
    NodeId prev = v.before;
    for (int i = 0; i < 4; ++i) {
      t.in_loop(m.loop, i);
      const NodeId t_i = loop.carried[0].after[static_cast<size_t>(i)];
      const NodeId f = glow ? t.add(t.mul(prev, t.c(0.5f)), t_i) : t.op(Op::Or, {prev, t.lt(t_i, far)}, Type::Bool);
      prev = t.select(loop.active[static_cast<size_t>(i)], f, prev);
      v.after.push_back(prev);
    }
    loop.carried.push_back(v);
    return m.loop;
  };
  TestProgram a;
  const LoopClassification c = classify_loop(a.program, build(a, true));
  EXPECT_EQ(c.variables[1], LoopVariableKind::Other);
  EXPECT_EQ(c.loop_class, LoopClassOverride::Plain);
  TestProgram b;
  const LoopClassification d = classify_loop(b.program, build(b, false));
  EXPECT_EQ(d.variables[1], LoopVariableKind::Dependent);
  EXPECT_EQ(d.loop_class, LoopClassOverride::Iterative);
}

TEST(PassesLoopClassesTest, PragmaOverrideWins) {
  TestProgram a;
  const RayMarch m = build_ray_march(a, 4, UpdateForm::Plain);
  a.program.loops[static_cast<size_t>(m.loop)].override_class = LoopClassOverride::Plain;
  const size_t before = a.program.trace.size();
  EXPECT_EQ(classify_loops(a.program).removed, 0u);
  EXPECT_EQ(a.program.trace.size(), before);
  EXPECT_EQ(a.program.loops[0].trace_class, LoopClassOverride::Plain);

  TestProgram b;
  const int loop = build_mandelbrot(b, 5);
  b.program.loops[static_cast<size_t>(loop)].override_class = LoopClassOverride::Iterative;
  const LoopClassification c = classify_loop(b.program, loop);
  EXPECT_EQ(c.loop_class, LoopClassOverride::Iterative);
  EXPECT_TRUE(c.overridden);
  classify_loops(b.program);
  EXPECT_TRUE(only_last_iteration_traced(b.program, loop));
}

TEST(PassesLoopClassesTest, NestedLoopsInsideEarlierIterationsOfAnIterativeLoopAreDropped) {
  TestProgram t;
  const RayMarch m = build_ray_march(t, 3, UpdateForm::Plain);
  // An inner loop instance inside outer iteration 0 and one inside iteration 2.
  const NodeId x = t.frag_x();
  const int inner0 = t.begin_loop(2, m.loop, 0), inner2 = t.begin_loop(2, m.loop, 2);
  t.in_loop(inner0, 1);
  const NodeId a = t.op(Op::Sin, {x});
  t.in_loop(inner2, 1);
  const NodeId b = t.op(Op::Cos, {x});
  t.out_of_loop();
  t.program.trace.push_back(a);
  t.program.trace.push_back(b);
  classify_loops(t.program);
  EXPECT_FALSE(t.traced(a));
  EXPECT_TRUE(t.traced(b));
}

}  // namespace
}  // namespace st

namespace st {
namespace {

TEST(PassesLoopClassesTest, UnwrittenIterationsCountAsUnchanged) {
  // Lowering leaves after[i] = kNoNode where a variable's value is dead (e.g. the last
  // iteration); it counts as keeping its previous value.
  TestProgram t;
  const RayMarch m = build_ray_march(t, 4, UpdateForm::Plain);
  LoopInfo& loop = t.program.loops[static_cast<size_t>(m.loop)];
  loop.carried[0].after[3] = kNoNode;
  loop.carried[1].after[3] = kNoNode;
  const LoopClassification c = classify_loop(t.program, m.loop);
  EXPECT_EQ(c.variables[0], LoopVariableKind::Additive);
  EXPECT_EQ(c.variables[1], LoopVariableKind::Dependent);
  loop.carried.push_back(CarriedValue{"gone", kNoNode, {kNoNode, kNoNode, kNoNode, kNoNode}, false});
  EXPECT_EQ(classify_loop(t.program, m.loop).loop_class, LoopClassOverride::Iterative);
}

}  // namespace
}  // namespace st
