// FpMode::Mesa, rule by rule (compiler/fp_mesa.h, docs/MESA_FP.md): for each rewrite a small
// shader is compiled in both modes and run by the interpreter at a fragCoord where the two
// forms round differently (found by searching, so the test cannot pass by coincidence); strict
// must give the source-order value, mesa the rewritten one, and `precise` the source-order one
// again. The values are computed here in plain C++ (-ffp-contract=off, one rounding per op).
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <functional>
#include <string>

#include "compiler/fp_mesa.h"
#include "compiler/graph_text.h"
#include "compiler/passes/pipeline.h"
#include "compiler/validate.h"
#include "tests/compiler/compile_helpers.h"

namespace st::test {
namespace {

using Form = std::function<float(float x, float y)>;

CompileOptions mode(FpMode m) {
  CompileOptions o;
  o.fp_mode = m;
  return o;
}

uint32_t bits(float v) { return std::bit_cast<uint32_t>(v); }

// First (x, y) on a fixed walk where the strict and Mesa forms differ.
std::pair<float, float> where_forms_differ(const Form& strict, const Form& mesa) {
  for (int i = 0; i < 100000; ++i) {
    const float x = 1.0f + float(i) * 0.000123f, y = 2.0f - float(i) * 0.0000771f;
    if (bits(strict(x, y)) != bits(mesa(x, y))) return {x, y};
  }
  ADD_FAILURE() << "the two forms never differ";
  return {1.0f, 2.0f};
}

// `body` assigns fragColor.x from x = fragCoord.x and y = fragCoord.y.
float run(const std::string& body, FpMode m, float x, float y) {
  Program p = compile_ok(shader("float x = fragCoord.x, y = fragCoord.y;\n" + body), mode(m));
  if (p.outputs.empty()) return NAN;
  return run_output(p, {{"fragCoord", {x, y}}})[0];
}

// strict gives `strict`, mesa gives `mesa`, and mesa with the value declared precise gives
// `precise_form` (strict for a rewrite rule; a built-in's expansion stays Mesa's). `expr` is
// the expression of x and y, used once (the rules look at use counts).
enum class Precise { KeepsStrict, KeepsExpansion };
void expect_rule(const std::string& expr, const Form& strict, const Form& mesa, Precise precise_form = Precise::KeepsStrict) {
  const auto [x, y] = where_forms_differ(strict, mesa);
  SCOPED_TRACE(expr + " at x = " + std::to_string(x) + ", y = " + std::to_string(y));
  const std::string plain = "fragColor = vec4(" + expr + ", 0.0, 0.0, 1.0);";
  const std::string precise = "precise float p = " + expr + ";\nfragColor = vec4(p, 0.0, 0.0, 1.0);";
  EXPECT_EQ(bits(run(plain, FpMode::Strict, x, y)), bits(strict(x, y)));
  EXPECT_EQ(bits(run(plain, FpMode::Mesa, x, y)), bits(mesa(x, y)));
  const float want = precise_form == Precise::KeepsStrict ? strict(x, y) : mesa(x, y);
  EXPECT_EQ(bits(run(precise, FpMode::Mesa, x, y)), bits(want)) << "precise";
}

TEST(FpMesa, ConstantsOfASumAreAddedFirst) {
  expect_rule("(x + 4.1) + 17.0", [](float x, float) { return (x + 4.1f) + 17.0f; },
              [](float x, float) { return (4.1f + 17.0f) + x; });
  expect_rule("(x * 7.123 + 4.1) + 17.0", [](float x, float) { return (x * 7.123f + 4.1f) + 17.0f; },
              [](float x, float) { return (4.1f + 17.0f) + x * 7.123f; });
  expect_rule("(x - 4.1) - 17.0", [](float x, float) { return (x - 4.1f) - 17.0f; },
              [](float x, float) { return (-4.1f + -17.0f) + x; });
  expect_rule("4.1 - (x + 17.0)", [](float x, float) { return 4.1f - (x + 17.0f); },
              [](float x, float) { return (4.1f - 17.0f) - x; });
}

TEST(FpMesa, ConstantsOfAProductAreMultipliedFirst) {
  expect_rule("0.1 * (x * 3.0)", [](float x, float) { return 0.1f * (x * 3.0f); },
              [](float x, float) { return (0.1f * 3.0f) * x; });
}

TEST(FpMesa, AConstantMovesIntoASumOrProductUsedOnce) {
  expect_rule("(x + y) + 0.3", [](float x, float y) { return (x + y) + 0.3f; },
              [](float x, float y) { return (x + 0.3f) + y; });
  expect_rule("(x - y) + 0.3", [](float x, float y) { return (x - y) + 0.3f; },
              [](float x, float y) { return (x + 0.3f) - y; });
  expect_rule("(x * y) * 3.0", [](float x, float y) { return (x * y) * 3.0f; },
              [](float x, float y) { return (x * 3.0f) * y; });
}

TEST(FpMesa, ASumUsedTwiceKeepsItsConstantOutside) {
  const auto [x, y] = where_forms_differ([](float a, float b) { return (a + b) + 0.3f; },
                                         [](float a, float b) { return (a + 0.3f) + b; });
  const std::string body = "float s = x + y; fragColor = vec4(s + 0.3, s, 0.0, 0.0);";
  EXPECT_EQ(bits(run(body, FpMode::Mesa, x, y)), bits((x + y) + 0.3f));
}

TEST(FpMesa, CommonFactorsAreTakenOut) {
  expect_rule("x * y + x * 1.7", [](float x, float y) { return x * y + x * 1.7f; },
              [](float x, float y) { return x * (y + 1.7f); });
}

TEST(FpMesa, ATermAndItsNegationCancel) {
  expect_rule("(x + y) - x", [](float x, float y) { return (x + y) - x; }, [](float, float y) { return y; });
}

TEST(FpMesa, ComparisonsWithConstantsFoldTheConstant) {
  // x + 0.3 < 1.7 becomes x < 1.7 - 0.3: different exactly where x + 0.3 rounds across 1.7.
  const float k = 1.7f - 0.3f;
  float x = k;
  for (int i = 0; i < 8; ++i) x = std::nextafter(x, 0.0f);
  for (int i = 0; i < 16 && ((x + 0.3f < 1.7f) == (x < k)); ++i) x = std::nextafter(x, 2.0f);
  ASSERT_NE(x + 0.3f < 1.7f, x < k);
  const std::string body = "fragColor = vec4(x + 0.3 < 1.7 ? 1.0 : 0.0);";
  EXPECT_EQ(run(body, FpMode::Strict, x, 0.0f), x + 0.3f < 1.7f ? 1.0f : 0.0f);
  EXPECT_EQ(run(body, FpMode::Mesa, x, 0.0f), x < k ? 1.0f : 0.0f);
  EXPECT_EQ(run("fragColor = vec4(1.7 > x + 0.3 ? 1.0 : 0.0);", FpMode::Mesa, x, 0.0f), x < k ? 1.0f : 0.0f);
  EXPECT_EQ(run("precise bool b = x + 0.3 < 1.7; fragColor = vec4(b ? 1.0 : 0.0);", FpMode::Mesa, x, 0.0f),
            x + 0.3f < 1.7f ? 1.0f : 0.0f);
  // As in NIR, where only the rewritten instruction's own exactness counts: a precise sum is
  // computed as written, but a comparison that reads it is not precise and is rewritten.
  EXPECT_EQ(run("precise float s = x + 0.3; fragColor = vec4(s < 1.7 ? 1.0 : 0.0);", FpMode::Mesa, x, 0.0f),
            x < k ? 1.0f : 0.0f);
}

TEST(FpMesa, SmallConstantPowersAreProducts) {
  Program p = compile_ok(shader("fragColor = vec4(pow(fragCoord.x, 2.0), pow(fragCoord.x, 4.0), pow(2.0, fragCoord.x), "
                                "pow(fragCoord.x, 3.0));"),
                         mode(FpMode::Mesa));
  const std::string text = graph_to_text(p);
  EXPECT_EQ(text.find(" Pow %"), text.rfind(" Pow %")) << "only pow(x, 3.0) stays a Pow:\n" << text;
  EXPECT_NE(text.find(" Exp2 %"), std::string::npos) << text;
  const float x = 1.37f;
  const std::vector<float> got = run_output(p, {{"fragCoord", {x, 0.0f}}});
  EXPECT_EQ(bits(got[0]), bits(x * x));
  EXPECT_EQ(bits(got[1]), bits((x * x) * (x * x)));
}

TEST(FpMesa, BuiltInsExpandInMesasOrder) {
  expect_rule("dot(vec3(x, y, 1.3), vec3(y, 1.7, x))",
              [](float x, float y) { return (x * y + y * 1.7f) + 1.3f * x; },
              // x0 + (x1 + x2), and x1 + x2 = y*1.7 + 1.3*x stays (no shared factor)
              [](float x, float y) { return x * y + (y * 1.7f + 1.3f * x); }, Precise::KeepsExpansion);
  expect_rule("smoothstep(0.0, 4.0, x)",
              [](float x, float) { float t = std::fmin(std::fmax(x / 4.0f, 0.0f), 1.0f); return (t * t) * (3.0f - 2.0f * t); },
              [](float x, float) { float t = std::fmin(std::fmax(x / 4.0f, 0.0f), 1.0f); return t * (t * (3.0f - 2.0f * t)); },
              Precise::KeepsExpansion);
  expect_rule("mix(x, y, x - 1.0)", [](float x, float y) { return x * (1.0f - (x - 1.0f)) + y * (x - 1.0f); },
              [](float x, float y) { return x + (x - 1.0f) * (y - x); }, Precise::KeepsExpansion);
}

TEST(FpMesa, PreciseReachesBackThroughEarlierAssignments) {
  const auto [x, y] = where_forms_differ([](float a, float) { return (a + 4.1f) + 17.0f; },
                                         [](float a, float) { return (4.1f + 17.0f) + a; });
  const std::string body = "float q = x + 4.1; precise float r = q + 17.0; fragColor = vec4(r);";
  EXPECT_EQ(bits(run(body, FpMode::Mesa, x, y)), bits((x + 4.1f) + 17.0f));
  // A later assignment to a precise variable is precise too.
  const std::string later = "precise float r = 0.0; r = (x + 4.1) + 17.0; fragColor = vec4(r);";
  EXPECT_EQ(bits(run(later, FpMode::Mesa, x, y)), bits((x + 4.1f) + 17.0f));
}

TEST(FpMesa, PreciseIsAnIdentifierWhereNoDeclarationFollows) {
  EXPECT_EQ(run("float precise = x * 2.0; fragColor = vec4(precise);", FpMode::Strict, 1.5f, 0.0f), 3.0f);
  EXPECT_EQ(run("precise vec2 v = vec2(x, 1.0); fragColor = vec4(v, 0.0, 1.0);", FpMode::Strict, 1.5f, 0.0f), 1.5f);
}

TEST(FpMesa, StrictIsTheDefaultAndUntouched) {
  const std::string src = shader("float x = fragCoord.x; fragColor = vec4((x + 4.1) + 17.0, dot(vec3(x), vec3(x, 1.0, 2.0)), "
                                 "mix(x, 2.0, x), smoothstep(0.0, 1.0, x));");
  EXPECT_EQ(graph_to_text(compile_ok(src)), graph_to_text(compile_ok(src, mode(FpMode::Strict))));
  EXPECT_NE(graph_to_text(compile_ok(src)), graph_to_text(compile_ok(src, mode(FpMode::Mesa))));
  EXPECT_EQ(parse_fp_mode("mesa"), FpMode::Mesa);
  EXPECT_EQ(parse_fp_mode("strict"), FpMode::Strict);
  EXPECT_FALSE(parse_fp_mode("fast").has_value());
}

TEST(FpMesa, RewrittenProgramsAreValidAndTraceable) {
  const std::string src = shader(
      "vec2 z = fragCoord / 640.0; for (int i = 0; i < 12; ++i) { z = mat2(z, -z.y, z.x) * z + vec2(-0.8, 0.156);"
      " if (dot(z, z) > 4.0) break; }\nfragColor = vec4(z, fract(sin(z.x * 7.123 + 4.1 + 17.0) * 43758.5453), 1.0);");
  Program p = compile_ok(src, mode(FpMode::Mesa));
  EXPECT_TRUE(validate(p).empty()) << validate(p).front();
  run_trace_passes(p, TracePipelineOptions{});
  EXPECT_FALSE(p.trace.empty());
  EXPECT_TRUE(validate(p).empty()) << validate(p).front();
}

}  // namespace
}  // namespace st::test
