// shadec simplify's parts: graph edits (identity when their parameter is, a loop cut equal
// to the shorter loop compiled from source), the cost model, the robust fits, and the
// search end to end on a tiny shader.
#include <gtest/gtest.h>

#include <unistd.h>

#include <bit>
#include <filesystem>
#include <fstream>
#include <cmath>
#include <random>
#include <string>

#include "apps/lib/learn/shader_setup.h"
#include "apps/lib/simplify/cost_model.h"
#include "apps/lib/simplify/graph_edit.h"
#include "apps/lib/simplify/simplify.h"
#include "apps/lib/simplify/surrogate_fit.h"
#include "compiler/compile.h"
#include "compiler/dce.h"
#include "compiler/glsl_emit.h"
#include "compiler/interpreter.h"
#include "tests/tools/conformance_grid.h"
#include "tests/tools/conformance_suite.h"
#include "tests/tools/mesa_oracle.h"

namespace st {
namespace {

Program compile_body(const std::string& body) {
  CompileResult r = compile_source("void mainImage(out vec4 fragColor, in vec2 fragCoord) {\n" + body + "\n}\n", "t.glsl");
  EXPECT_TRUE(r.ok()) << r.format_diagnostics();
  return r.ok() ? std::move(*r.program) : Program{};
}

// fragColor's bits at a grid of fragCoords and times.
std::vector<uint32_t> colour_bits(const Program& p) {
  std::vector<uint32_t> bits;
  for (float x : {0.5f, 3.25f, 17.5f, 101.0f})
    for (float y : {0.5f, 9.75f, 55.5f})
      for (float t : {0.0f, 1.3f}) {
        std::vector<Value> in(p.inputs.size(), Value::f(0));
        for (size_t i = 0; i < p.inputs.size(); ++i) {
          if (p.inputs[i].name == "fragCoord") in[i] = Value::f(p.inputs[i].component ? y : x);
          if (p.inputs[i].name == "iTime") in[i] = Value::f(t);
        }
        const std::vector<Value> v = interpret(p.graph, in);
        for (NodeId c : p.outputs[0].components) bits.push_back(std::bit_cast<uint32_t>(v[c].as_f()));
      }
  return bits;
}

std::string octaves(int n) {
  return "vec2 p = fragCoord * 0.01; float v = 0.0; float a = 0.5;\n"
         "for (int i = 0; i < " + std::to_string(n) + "; i++) { v += a * sin(p.x + iTime * float(i)); p *= 2.03; a *= 0.5; }\n"
         "fragColor = vec4(v, p.x, p.y, 1.0);";
}

TEST(GraphEdit, NoEditsAndFullLengthCutsChangeNothing) {
  const Program p = compile_body(octaves(6));
  const std::vector<uint32_t> expected = colour_bits(p);
  EXPECT_EQ(colour_bits(apply_edits(p, {})), expected);
  const std::vector<LoopGroup> groups = loop_groups(p);
  ASSERT_EQ(groups.size(), 1u);
  EXPECT_EQ(groups[0].iterations, 6);
  const Edit full = truncate_loop(p, groups[0], 6);
  EXPECT_TRUE(full.replacements.empty());
  EXPECT_EQ(colour_bits(apply_edits(p, std::vector<Edit>{full})), expected);
  // Extrapolating by a factor of one is no correction.
  const std::vector<float> ones(carried_cuts(p, groups[0], 3).size(), 1.0f);
  EXPECT_EQ(colour_bits(apply_edits(p, std::vector<Edit>{truncate_loop(p, groups[0], 3, ones)})),
            colour_bits(apply_edits(p, std::vector<Edit>{truncate_loop(p, groups[0], 3)})));
}

TEST(GraphEdit, CuttingALoopIsTheShorterLoop) {
  const Program p = compile_body(octaves(6));
  const Program cut = apply_edits(p, std::vector<Edit>{truncate_loop(p, loop_groups(p)[0], 2)});
  EXPECT_EQ(colour_bits(cut), colour_bits(compile_body(octaves(2))));
  EXPECT_LT(estimated_cost(cut), estimated_cost(p));
  EXPECT_LT(cut.graph.size(), p.graph.size());
}

TEST(GraphEdit, ConstantAndPolynomialReplaceEveryRead) {
  const Program p = compile_body("float a = sin(fragCoord.x) * 0.0 + 3.0 * fragCoord.x - 2.0 * fragCoord.y + 1.0;\n"
                                 "fragColor = vec4(a, a * a, exp(a * 0.01), 1.0);");
  // The node computing `a`: the one fragColor.x reads.
  const NodeId a = p.outputs[0].components[0];
  Edit constant{"a -> 7", {{Replacement::Kind::Constant, a, 7.0f}}, {}};
  const Program c = apply_edits(p, std::vector<Edit>{constant});
  std::vector<Value> in(c.inputs.size(), Value::f(5));
  const std::vector<Value> v = interpret(c.graph, in);
  EXPECT_EQ(v[c.outputs[0].components[0]].as_f(), 7.0f);
  EXPECT_EQ(v[c.outputs[0].components[1]].as_f(), 49.0f);

  Replacement poly;
  poly.kind = Replacement::Kind::Polynomial;
  poly.node = a;
  poly.polynomial.inputs = {uint32_t(p.find_input("fragCoord", 0)), uint32_t(p.find_input("fragCoord", 1))};
  poly.polynomial.offset = {0, 0};
  poly.polynomial.scale = {1, 1};
  poly.polynomial.terms = Polynomial::all_terms(2, 1);  // 1, x, y
  poly.polynomial.coefficients = {1, 3, -2};
  const Program q = apply_edits(p, std::vector<Edit>{Edit{"a -> fit", {poly}, {}}});
  EXPECT_EQ(colour_bits(q), colour_bits(compile_body("float a = 1.0 + 3.0 * fragCoord.x + -2.0 * fragCoord.y;\n"
                                                     "fragColor = vec4(a, a * a, exp(a * 0.01), 1.0);")));
}

// What simplify writes is the edited graph: our compiler reads it back to the same bits, and
// Mesa renders it as our interpreter evaluates the edited program.
TEST(GraphEdit, EditedProgramRoundTripsThroughGlslAndRendersInMesa) {
  const Program p = compile_body(octaves(6));
  Replacement poly;
  poly.kind = Replacement::Kind::Polynomial;
  poly.node = p.outputs[0].components[1];
  poly.polynomial.inputs = {uint32_t(p.find_input("fragCoord", 0))};
  poly.polynomial.offset = {10};
  poly.polynomial.scale = {0.25};
  poly.polynomial.terms = Polynomial::all_terms(1, 2);
  poly.polynomial.coefficients = {0.5, -0.125, 0.03125};
  const std::vector<Edit> edits{truncate_loop(p, loop_groups(p)[0], 3), Edit{"p.x -> fit", {poly}, {}}};
  const Program edited = apply_edits(p, edits);
  const std::string text = emit_glsl(edited, {{"edited"}});
  CompileResult back = compile_source(text, "emitted.glsl");
  ASSERT_TRUE(back.ok()) << back.format_diagnostics();
  EXPECT_EQ(colour_bits(*back.program), colour_bits(edited));

  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / ("shadetrace_simplify_mesa_" + std::to_string(getpid()) + ".glsl");
  std::ofstream(file) << text;
  const tools::MesaSampling grid = tools::conformance_sampling(edited);
  const tools::MesaResult mesa = tools::run_mesa_render(tools::mesa_render_binary(), file.string(), "llvmpipe", grid);
  std::filesystem::remove(file);
  if (mesa.status == tools::MesaResult::Status::NoContext) GTEST_SKIP() << "no Mesa context: " << mesa.log;
  ASSERT_EQ(mesa.status, tools::MesaResult::Status::Ok) << mesa.log;
  std::string unknown;
  const std::vector<float> ours = tools::interpret_grid(edited, grid, &unknown);
  ASSERT_TRUE(unknown.empty()) << unknown;
  EXPECT_GE(tools::share_within(ours.data(), mesa.rgba.data(), grid.count(), tools::kConformanceTolerance),
            tools::kConformanceBarWithoutSineHash);
}

TEST(GraphEdit, RefusesReplacementsItCannotPlace) {
  const Program p = compile_body(octaves(3));
  Edit bad{"forward", {{Replacement::Kind::Alias, 2, 0, {}, 5}}, {}};
  EXPECT_THROW(apply_edits(p, std::vector<Edit>{bad}), std::invalid_argument);
  Edit outside{"outside", {{Replacement::Kind::Constant, NodeId(p.graph.size() + 3), 0}}, {}};
  EXPECT_THROW(apply_edits(p, std::vector<Edit>{outside}), std::invalid_argument);
}

TEST(CostModel, ADominatedSubgraphCostsWhatItComputes) {
  const Program p = compile_body("float cheap = fragCoord.x + 1.0;\n"
                                 "float costly = sin(cos(fragCoord.y) * exp(fragCoord.y));\n"
                                 "fragColor = vec4(cheap + costly, cheap, 0.0, 1.0);");
  const std::vector<double> dominated = dominated_costs(p);
  const NodeId sum = p.outputs[0].components[0];
  const NodeId costly = p.graph[sum].arg(1) == p.outputs[0].components[1] ? p.graph[sum].arg(0) : p.graph[sum].arg(1);
  EXPECT_EQ(dominated[costly], op_weight(Op::Sin) + op_weight(Op::Cos) + op_weight(Op::Exp) + op_weight(Op::Mul));
  // `cheap` is read twice, by the sum and by an output: the sum does not dominate it.
  EXPECT_EQ(dominated[sum], dominated[costly] + op_weight(Op::Add));
  EXPECT_EQ(estimated_cost(p), dominated[sum] + op_weight(Op::Add));
}

TEST(SurrogateFit, RecoversAPolynomialDespiteOutliers) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2, 3);
  std::normal_distribution<double> noise(0, 0.01);
  std::vector<double> x, y;
  for (int i = 0; i < 2000; ++i) {
    const double a = u(rng), b = u(rng);
    x.insert(x.end(), {a, b});
    y.push_back(1.5 - 2 * a + 0.25 * b + 0.75 * a * b - 0.5 * b * b + noise(rng) + (i % 20 == 0 ? 40.0 : 0.0));
  }
  const FitResult r = fit_polynomial(x, y, {0, 1}, FitOptions{2, 100});
  ASSERT_EQ(r.polynomial.terms.size(), 6u);
  for (double a : {-1.0, 0.0, 2.5})
    for (double b : {-1.5, 0.5, 2.0}) {
      const double xs[] = {a, b};
      EXPECT_NEAR(r.polynomial.evaluate(xs), 1.5 - 2 * a + 0.25 * b + 0.75 * a * b - 0.5 * b * b, 0.01) << a << " " << b;
    }
  EXPECT_THROW(fit_polynomial(std::vector<double>{1, 2}, std::vector<double>{1, 2}, {0, 1}), std::invalid_argument);
}

TEST(SurrogateFit, ExtrapolationScaleOfAnAccumulator) {
  // A sum of four equal terms cut after two: the fitted factor doubles what was added.
  std::vector<double> before, kept, full;
  for (int i = 0; i < 100; ++i) {
    const double b = 0.1 * i, step = std::sin(0.3 * i);
    before.push_back(b);
    kept.push_back(b + 2 * step);
    full.push_back(b + 4 * step);
  }
  EXPECT_NEAR(fit_extrapolation(before, kept, full), 2.0, 1e-9);
  EXPECT_EQ(fit_extrapolation(before, before, full), 1.0);
}

TEST(Simplify, ReachesTheBudgetOnATinyShaderWithLittleError) {
  const DenoiseScene scene =
      load_denoise_scene(std::string(SHADETRACE_SOURCE_DIR) + "/tests/apps/data/tiny_octaves.glsl", TraceChoice{"full"});
  SimplifyOptions o;
  o.budget = 0.6;
  o.width = 48;
  o.error_views = 2;
  o.fit_views = 1;
  o.timing_repeats = 1;
  o.timing_width = 48;
  o.threads = 1;
  const SimplifyResult r = simplify(scene, o);
  ASSERT_TRUE(r.within_budget);
  ASSERT_GE(r.path.size(), 2u);
  for (size_t s = 1; s < r.path.size(); ++s) EXPECT_LT(r.path[s].cost, r.path[s - 1].cost);
  const VariantPoint& chosen = r.path[r.chosen];
  EXPECT_LE(chosen.cost_fraction, 0.6);
  EXPECT_LT(chosen.flip, 0.05);
  EXPECT_EQ(r.path.front().mse, 0.0);
  for (size_t i : chosen.edits) EXPECT_FALSE(r.candidates[i].label.empty());
}

}  // namespace
}  // namespace st
