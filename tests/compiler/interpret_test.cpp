// Self-checking shaders: compiled, run through the reference interpreter, and compared to
// values computed by hand or with GLM (never by our own compiler).
#include <gtest/gtest.h>

#include <bit>
#include <cmath>

#include <glm/glm.hpp>

#include "tests/compiler/compile_helpers.h"

namespace st::test {
namespace {

void expect_color(const std::vector<float>& got, const std::vector<float>& want, float tol = 1e-6f) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(got[i], want[i], tol) << "component " << i;
}

TEST(Interpret, SwizzleReadWriteAndCompoundAssign) {
  expect_color(eval_color("vec3 a = vec3(1.0, 2.0, 3.0); a.xz *= 2.0; a.y += a.x;\n"
                          "fragColor = vec4(a.zyx, a.x + a.y);"),
               {6, 4, 2, 6});
  expect_color(eval_color("vec4 c = vec4(0.0); c.wx = vec2(1.0, 2.0); c.rgb.b = 5.0; fragColor = c;"), {2, 0, 5, 1});
}

TEST(Interpret, IntegerArithmeticAndBits) {
  expect_color(eval_color("int i = 17; int j = i / 5; int k = i % 5; uint u = 0xF0u >> 4u;\n"
                          "int m = -7 / 2; fragColor = vec4(float(j), float(k), float(u), float((i & 3) | 8) + float(m));"),
               {3, 2, 15, 9 - 3});
  expect_color(eval_color("uint h = 2654435761u * 3u; int s = 1 << 4; ivec2 v = ivec2(5, 6) * 2 - 1;\n"
                          "fragColor = vec4(float(h >> 28u), float(s), float(v.x), float(v.y ^ 1));"),
               {float((2654435761u * 3u) >> 28), 16, 9, float(11 ^ 1)});
}

TEST(Interpret, MatricesAreColumnMajorLikeGlm) {
  glm::mat3 m(1, 2, 3, 0, 1, 4, 5, 6, 0);  // GLM is column-major too
  glm::vec3 v(0.5f, -1.0f, 2.0f);
  glm::vec3 mv = m * v, vm = v * m;
  glm::mat3 mm = m * glm::transpose(m);
  glm::mat3 inv = glm::inverse(m);
  std::string pre = "mat3 m = mat3(1.0, 2.0, 3.0, 0.0, 1.0, 4.0, 5.0, 6.0, 0.0); vec3 v = vec3(0.5, -1.0, 2.0);\n";
  expect_color(eval_color(pre + "fragColor = vec4(m * v, m[1][2]);"), {mv.x, mv.y, mv.z, 4});
  expect_color(eval_color(pre + "fragColor = vec4(v * m, determinant(m));"), {vm.x, vm.y, vm.z, glm::determinant(m)}, 1e-5f);
  expect_color(eval_color(pre + "mat3 p = m * transpose(m); fragColor = vec4(p[0][0], p[1][2], p[2][1], p[2][2]);"),
               {mm[0][0], mm[1][2], mm[2][1], mm[2][2]});
  expect_color(eval_color(pre + "mat3 i = inverse(m); fragColor = vec4(i[0][0], i[1][2], i[2][1], i[0][2]);"),
               {inv[0][0], inv[1][2], inv[2][1], inv[0][2]}, 1e-5f);
  expect_color(eval_color("mat2 d = mat2(3.0); mat3 s = mat3(mat4(2.0)); fragColor = vec4(d[0][0], d[0][1], s[2][2], s[1][0]);"),
               {3, 0, 2, 0});
  glm::mat2 r(0.6f, 0.8f, -0.8f, 0.6f);
  glm::vec2 p = r * glm::vec2(1, 2);
  expect_color(eval_color("mat2 r = mat2(0.6, 0.8, -0.8, 0.6); vec2 p = vec2(1.0, 2.0); p *= r; vec2 q = r * vec2(1.0, 2.0);\n"
                          "fragColor = vec4(p, q);"),
               {(glm::vec2(1, 2) * r).x, (glm::vec2(1, 2) * r).y, p.x, p.y}, 1e-6f);
}

// textureSize is iChannelResolution[N] (what the renderer sets from the bound image) halved
// per level, at least 1; an unbound channel (resolution 0) stays 0.
TEST(Interpret, TextureSizeHalvesPerLevelFromTheChannelResolution) {
  const InputValues sizes = {{"iChannelResolution[2]", {128, 48, 1}}};
  expect_color(eval_color("ivec2 a = textureSize(iChannel2, 0), b = textureSize(iChannel2, 3);\n"
                          "fragColor = vec4(a, b);",
                          sizes),
               {128, 48, 16, 6});
  expect_color(eval_color("ivec2 a = textureSize(iChannel2, 7), b = textureSize(iChannel1, 0);\n"
                          "fragColor = vec4(a, b);",
                          sizes),
               {1, 1, 0, 0});
}

TEST(Interpret, ConstantLoopWithBreakAndContinue) {
  expect_color(eval_color("float s = 0.0; for (int i = 0; i < 10; i++) { if (i == 8) break; if (i % 2 == 1) continue; s += float(i); }\n"
                          "fragColor = vec4(s);"),
               {12, 12, 12, 12});
}

TEST(Interpret, DataDependentBreakUsesMasks) {
  Program p = compile_ok(shader("float s = 0.0; int n = 0;\n"
                                "for (int i = 0; i < 10; i++) { if (float(i) > iTime) break; s += float(i); n++; }\n"
                                "fragColor = vec4(s, float(n), 0.0, 1.0);"));
  expect_color(run_output(p, {{"iTime", {3.5f}}}), {6, 4, 0, 1});
  expect_color(run_output(p, {{"iTime", {-1.0f}}}), {0, 0, 0, 1});
  expect_color(run_output(p, {{"iTime", {100.0f}}}), {45, 10, 0, 1});
  ASSERT_EQ(p.loops.size(), 1u);
  EXPECT_EQ(p.loops[0].iterations, 10);
}

TEST(Interpret, EarlyReturnFromLoopInsideFunction) {
  Program p = compile_ok("float first_at_least(float x) {\n"
                         "  for (int i = 0; i < 5; i++) { if (float(i) >= x) return float(i) * 10.0; }\n"
                         "  return -1.0;\n}\n" +
                         shader("fragColor = vec4(first_at_least(iTime), first_at_least(2.0), 0.0, 1.0);"));
  expect_color(run_output(p, {{"iTime", {2.5f}}}), {30, 20, 0, 1});
  expect_color(run_output(p, {{"iTime", {7.0f}}}), {-1, 20, 0, 1});
}

TEST(Interpret, OutAndInoutParameters) {
  Program p = compile_ok("void step2(inout float x, out float y) { x += 1.0; y = x * 2.0; }\n" +
                         shader("float a = iTime; float b = 5.0; step2(a, b); step2(a, b); fragColor = vec4(a, b, 0.0, 0.0);"));
  expect_color(run_output(p, {{"iTime", {1.0f}}}), {3, 6, 0, 0});
}

TEST(Interpret, StructsArraysAndDynamicIndexing) {
  Program p = compile_ok("struct Light { vec3 color; float power; };\n"
                         "Light make(float k) { return Light(vec3(k, 2.0 * k, 0.5), k * k); }\n" +
                         shader("float a[4] = float[4](1.0, 2.0, 3.0, 4.0); int k = int(iTime);\n"
                                "a[k] = 10.0; Light l[2]; l[0] = make(2.0); l[1] = make(3.0);\n"
                                "Light pick = l[k - 1]; float len = float(a.length());\n"
                                "fragColor = vec4(a[0] + a[1], a[2] * a[k + 1], pick.color.y + pick.power, len);"));
  // iTime = 2: a = {1, 2, 10, 4}; pick = l[1]: color.y = 6, power = 9
  expect_color(run_output(p, {{"iTime", {2.0f}}}), {3, 40, 15, 4});
  // iTime = 1: a = {1, 10, 3, 4}; a[k+1] = 3; pick = l[0]: 4 + 4
  expect_color(run_output(p, {{"iTime", {1.0f}}}), {11, 9, 8, 4});
}

TEST(Interpret, OverloadsResolveByExactType) {
  Program p = compile_ok("float f(float x) { return x + 1.0; }\nfloat f(vec2 x) { return x.x * x.y + 10.0; }\n"
                         "float f(int x) { return float(x) * 100.0; }\n" +
                         shader("fragColor = vec4(f(1.0), f(vec2(3.0, 2.0)), f(3), 0.0);"));
  expect_color(run_output(p, {}), {2, 16, 300, 0});
}

TEST(Interpret, ShortCircuitAndTernarySideEffects) {
  Program p = compile_ok(shader("int n = 0; bool b = (iTime > 1.0) && (++n > 0); bool c = (iTime > 1.0) || (n++ > 5);\n"
                                "float t = iTime > 1.0 ? 7.0 : 8.0;\n"
                                "fragColor = vec4(float(n), b ? 1.0 : 0.0, c ? 1.0 : 0.0, t);"));
  expect_color(run_output(p, {{"iTime", {0.0f}}}), {1, 0, 0, 8});
  expect_color(run_output(p, {{"iTime", {2.0f}}}), {1, 1, 1, 7});
}

TEST(Interpret, SwitchWithFallthroughAndDefault) {
  Program p = compile_ok(shader("int k = int(iTime); float r = 0.0;\n"
                                "switch (k) { case 0: r += 1.0; case 1: r += 10.0; break; default: r = -1.0; break; case 5: r = 5.0; }\n"
                                "fragColor = vec4(r);"));
  EXPECT_FLOAT_EQ(run_output(p, {{"iTime", {0}}})[0], 11);
  EXPECT_FLOAT_EQ(run_output(p, {{"iTime", {1}}})[0], 10);
  EXPECT_FLOAT_EQ(run_output(p, {{"iTime", {3}}})[0], -1);
  EXPECT_FLOAT_EQ(run_output(p, {{"iTime", {5}}})[0], 5);
}

TEST(Interpret, WhileAndDoWhileWithLoopMaxPragma) {
  Program p = compile_ok(shader("float t = 0.0; int steps = 0;\n#pragma shadetrace loop_max 20\n"
                                "while (t < iTime) { t += 1.5; steps++; }\n"
                                "float u = 10.0;\n#pragma shadetrace loop_max 8\ndo { u -= 4.0; } while (u > iTime);\n"
                                "fragColor = vec4(t, float(steps), u, 0.0);"));
  expect_color(run_output(p, {{"iTime", {4.0f}}}), {4.5f, 3, 2, 0});
  expect_color(run_output(p, {{"iTime", {100.0f}}}), {30, 20, 6, 0});  // capped at 20 / first pass
  ASSERT_EQ(p.loops.size(), 2u);
  EXPECT_EQ(p.loops[0].iterations, 20);
}

// Conditions that mix data with a bounded counter unroll without a pragma, to the counter's
// bound; the failing check's side effects (`++i`, `steps++`) happen as in GLSL, so a lane
// that runs to the bound ends one past it. Values as Mesa's llvmpipe gives them
// (shaders/conformance/data_loop_conditions.glsl compares whole pictures).
TEST(Interpret, LoopConditionsThatMixDataWithACounter) {
  const std::string body =
      "vec2 c = iMouse.xy; const int max_iter = 16; int n = 0; vec2 z = vec2(0.0);\n"
      "while (length(z) <= 2.0 && n < max_iter) { z = vec2(z.x * z.x - z.y * z.y, 2.0 * z.x * z.y) + c; n++; }\n"
      "float i = 0.0; vec2 w = vec2(0.0);\n"
      "for (; ++i <= 16.0 && dot(w, w) < 4.0;) w = vec2(w.x * w.x - w.y * w.y, 2.0 * w.x * w.y) + c;\n"
      "float s = 1.0; int steps = 0;\n"
      "for (int k = 0; s > iTime && steps++ < 10;) s *= 0.5;\n"
      "fragColor = vec4(float(n), i, float(steps), s);";
  Program p = compile_ok(shader(body));
  ASSERT_EQ(p.loops.size(), 3u);
  EXPECT_EQ(p.loops[0].iterations, 16);
  EXPECT_EQ(p.loops[1].iterations, 16);
  EXPECT_EQ(p.loops[2].iterations, 10);
  // Inside the set (c = 0): both escape loops run to their bound; s halves 10 times, steps
  // is incremented by the 11th check too.
  expect_color(run_output(p, {{"iMouse", {0.0f, 0.0f, 0, 0}}, {"iTime", {0.0f}}}), {16, 17, 11, 1.0f / 1024});
  // Outside (c = 3): z escapes after one step; ++i runs at the first check (1), again at the
  // second (2) where dot(w, w) = 9 fails. s > 0.3 holds for 1, 0.5: the third check fails at
  // its first operand and leaves steps at 2.
  expect_color(run_output(p, {{"iMouse", {3.0f, 0.0f, 0, 0}}, {"iTime", {0.3f}}}), {1, 2, 2, 0.25f});
}

// A loop capped by its pragma still makes the final condition check of the lanes that run to
// the cap, with its side effects.
TEST(Interpret, LoopMaxCapStillChecksTheConditionOnce) {
  Program p = compile_ok(shader("float i = 0.0;\n#pragma shadetrace loop_max 8\n"
                                "for (; ++i <= iTime;) {}\nfragColor = vec4(i);"));
  expect_color(run_output(p, {{"iTime", {100.0f}}}), {9, 9, 9, 9});  // 8 iterations, the 9th check
  expect_color(run_output(p, {{"iTime", {3.0f}}}), {4, 4, 4, 4});     // left at the 4th check
}

// Derivatives as llvmpipe takes them (shaders/conformance/derivatives_aa.glsl compares whole
// pictures): the difference between the two pixels of the quad along the pixel's own row
// (dFdx) or column (dFdy), higher minus lower, the same for both pixels of the pair.
TEST(Interpret, DerivativesTakeTheQuadNeighbour) {
  Program p = compile_ok(shader("float q = fragCoord.x * fragCoord.x * fragCoord.y;\n"
                                "fragColor = vec4(dFdx(q), dFdy(q), fwidth(-q), dFdx(iTime));"));
  auto at = [&](float x, float y) {
    const float px = std::floor(x), py = std::floor(y);
    return run_output(p, {{"fragCoord", {x, y}}, {"quadParity", {std::fmod(px, 2.0f), std::fmod(py, 2.0f)}}});
  };
  // Pixel (10, 3) pairs with 11 along x and with 2 along y; pixel (11, 2) with 10 and 3.
  const float dx = (11.5f * 11.5f - 10.5f * 10.5f) * 3.5f, dy = 10.5f * 10.5f * (3.5f - 2.5f);
  expect_color(at(10.5f, 3.5f), {dx, dy, dx + dy, 0});
  const float dx2 = (11.5f * 11.5f - 10.5f * 10.5f) * 2.5f, dy2 = 11.5f * 11.5f * (3.5f - 2.5f);
  expect_color(at(11.5f, 2.5f), {dx2, dy2, dx2 + dy2, 0});
}

// A derivative is one value for both pixels of the pair, so its derivative along the same
// axis is 0, as on a GPU; across the other axis it is the mixed difference of the quad.
TEST(Interpret, DerivativesOfDerivatives) {
  Program p = compile_ok(shader("float q = fragCoord.x * fragCoord.x * fragCoord.y;\n"
                                "fragColor = vec4(dFdx(dFdx(q)), dFdy(dFdx(q)), dFdx(dFdy(q)), dFdy(dFdy(q)));"));
  const std::vector<float> c = run_output(p, {{"fragCoord", {10.5f, 3.5f}}, {"quadParity", {0.0f, 1.0f}}});
  const float mixed = (11.5f * 11.5f - 10.5f * 10.5f) * (3.5f - 2.5f);
  expect_color(c, {0, mixed, mixed, 0});
}

// modf's out parameter takes trunc(x), the result x - trunc(x): both with x's sign.
TEST(Interpret, ModfSplitsWithTheSignOfX) {
  expect_color(eval_color("float k; float f = modf(-2.75, k); vec2 i2; vec2 f2 = modf(vec2(3.5, -0.25), i2);\n"
                          "fragColor = vec4(f, k, f2.x + i2.x, f2.y);"),
               {-0.75f, -2.0f, 3.5f, -0.25f});
  EXPECT_NE(diagnostics_of(shader("float k; fragColor = vec4(modf(vec2(1.5), k), 0.0, 0.0);")).find("modf needs"),
            std::string::npos);
}

TEST(Interpret, DerivativeOfARendererInputIsRefused) {
  const std::string err = diagnostics_of("in vec3 rayDir;\nvoid mainImage(out vec4 fragColor, in vec2 fragCoord) {\n"
                                        "  fragColor = vec4(fwidth(rayDir.x * fragCoord.x));\n}\n");
  EXPECT_NE(err.find("'fwidth' of a value that depends on 'rayDir' is not supported"), std::string::npos) << err;
}

TEST(Interpret, CommonBuiltinsMatchCMath) {
  float x = -1.25f;
  Program p = compile_ok(shader("float x = iTime;\n"
                                "fragColor = vec4(mod(x, 0.75), fract(x), smoothstep(-2.0, 0.0, x), clamp(x * 3.0, -2.0, 2.0));"));
  float t = (x + 2.0f) / 2.0f;
  expect_color(run_output(p, {{"iTime", {x}}}),
               {x - 0.75f * std::floor(x / 0.75f), x - std::floor(x), t * t * (3.0f - 2.0f * t), -2.0f}, 1e-6f);
  Program q = compile_ok(shader("float x = iTime;\n"
                                "fragColor = vec4(atan(x, -2.0), pow(2.0, x), step(0.0, x), mix(1.0, 3.0, 0.25));"));
  expect_color(run_output(q, {{"iTime", {x}}}), {std::atan2(x, -2.0f), std::pow(2.0f, x), 0, 1.5f}, 1e-6f);
}

TEST(Interpret, GeometricBuiltinsMatchGlm) {
  glm::vec3 a(1.0f, -2.0f, 0.5f), b(0.3f, 0.4f, -1.2f);
  glm::vec3 n = glm::normalize(b);
  glm::vec3 c = glm::cross(a, b), r = glm::reflect(glm::normalize(a), n), rf = glm::refract(glm::normalize(a), n, 0.7f);
  std::string pre = "vec3 a = vec3(1.0, -2.0, 0.5); vec3 b = vec3(0.3, 0.4, -1.2); vec3 n = normalize(b);\n";
  expect_color(eval_color(pre + "fragColor = vec4(cross(a, b), dot(a, b));"), {c.x, c.y, c.z, glm::dot(a, b)}, 1e-5f);
  expect_color(eval_color(pre + "fragColor = vec4(reflect(normalize(a), n), length(a));"), {r.x, r.y, r.z, glm::length(a)}, 1e-5f);
  expect_color(eval_color(pre + "fragColor = vec4(refract(normalize(a), n, 0.7), distance(a, b));"),
               {rf.x, rf.y, rf.z, glm::distance(a, b)}, 1e-5f);
  glm::vec3 ff = glm::faceforward(n, a, b);
  expect_color(eval_color(pre + "fragColor = vec4(faceforward(n, a, b), 0.0);"), {ff.x, ff.y, ff.z, 0}, 1e-6f);
}

TEST(Interpret, BitcastsAndPredicates) {
  Program p = compile_ok(shader("float x = iTime; int b = floatBitsToInt(x); uint u = floatBitsToUint(-x);\n"
                                "float back = intBitsToFloat(b + 1); bool n = isnan(x / 0.0 - x / 0.0); bool i = isinf(1.0 / (x - x));\n"
                                "fragColor = vec4(float(b >> 23), float(u >> 31u), back, (n && i) ? 1.0 : 0.0);"));
  float x = 1.5f;
  int32_t bits = std::bit_cast<int32_t>(x);
  expect_color(run_output(p, {{"iTime", {x}}}), {float(bits >> 23), 1, std::bit_cast<float>(bits + 1), 1});
}

TEST(Interpret, VectorRelationalBuiltins) {
  expect_color(eval_color("bvec3 l = lessThan(vec3(1.0, 5.0, 2.0), vec3(2.0)); bvec3 e = equal(ivec3(1, 2, 3), ivec3(1, 0, 3));\n"
                          "fragColor = vec4(any(l) ? 1.0 : 0.0, all(l) ? 1.0 : 0.0, all(not(not(e))) ? 1.0 : 0.0, e.z ? 1.0 : 0.0);"),
               {1, 0, 0, 1});
}

TEST(Interpret, GlobalsConstsAndMacros) {
  Program p = compile_ok("#define SCALE 2.0\n#define SQ(x) ((x) * (x))\n#if defined(SCALE) && SCALE_INT > 1\n"
                         "#error wrong branch\n#elif !defined(NOPE)\nconst float k = SQ(SCALE) + 1.0;\n#endif\n"
                         "float counter = 0.0;\nvoid bump() { counter += k; }\n" +
                         shader("bump(); bump(); fragColor = vec4(counter, SQ(iTime + 1.0), 0.0, 0.0);"));
  expect_color(run_output(p, {{"iTime", {2.0f}}}), {10, 9, 0, 0});
}

TEST(Interpret, UniformsPerPixelInputsAndAuxOutputs) {
  Program p = compile_ok("in vec3 rayDir;\nout float depth;\nout vec3 normal;\n"
                         "void mainImage(out vec4 c, in vec2 pos) {\n"
                         "  vec2 uv = pos / iResolution.xy; depth = rayDir.z * 2.0; normal = vec3(float(iFrame), iMouse.zw);\n"
                         "  c = vec4(uv, iTime, 1.0);\n}\n");
  ASSERT_EQ(p.outputs.size(), 3u);
  EXPECT_EQ(p.outputs[0].name, "fragColor");
  EXPECT_EQ(p.outputs[1].name, "depth");
  EXPECT_EQ(p.outputs[2].name, "normal");
  InputValues in{{"fragCoord", {32, 16}}, {"iResolution", {64, 32, 1}}, {"iTime", {0.25f}},
                 {"rayDir", {0, 0, -0.5f}}, {"iFrame", {7}}, {"iMouse", {1, 2, 3, 4}}};
  expect_color(run_output(p, in), {0.5f, 0.5f, 0.25f, 1});
  expect_color(run_output(p, in, "depth"), {-1.0f});
  expect_color(run_output(p, in, "normal"), {7, 3, 4});
  int frag = p.find_input("fragCoord", 0);
  ASSERT_GE(frag, 0);
  EXPECT_EQ(p.inputs[size_t(frag)].kind, InputKind::FragCoord);
  EXPECT_EQ(p.inputs[size_t(p.find_input("rayDir", 2))].kind, InputKind::PerPixel);
  EXPECT_EQ(p.find_input("rayDir", 0), -1);  // never read: not an input slot
  EXPECT_EQ(p.inputs[size_t(p.find_input("iFrame", 0))].type, Type::I32);
}

TEST(Interpret, ConversionsFollowGlsl) {
  expect_color(eval_color("int a = int(-2.7); uint b = uint(3.9); bool c = bool(0.5); float d = float(true);\n"
                          "ivec2 e = ivec2(vec2(1.5, -1.5)); fragColor = vec4(float(a), float(b), c ? d : 0.0, float(e.x + e.y));"),
               {-2, 3, 1, 0});
  expect_color(eval_color("vec4 v = vec4(vec2(1.0, 2.0), 3.0, 4.0); vec2 w = vec2(v); mat2 m = mat2(v);\n"
                          "fragColor = vec4(w, m[1]);"),
               {1, 2, 3, 4});
}


TEST(Interpret, CounterDeclaredBeforeTheLoopStaysConstantForRunningLanes) {
  // `i` lives on after the loop, so its update is masked; the loop bound still unrolls.
  Program p = compile_ok(shader("int i; float s = 0.0;\n"
                                "for (i = 0; i < 6; i++) { if (s > iTime) break; s += 1.0; }\n"
                                "fragColor = vec4(float(i), s, 0.0, 0.0);"));
  expect_color(run_output(p, {{"iTime", {2.5f}}}), {3, 3, 0, 0});
  expect_color(run_output(p, {{"iTime", {50.0f}}}), {6, 6, 0, 0});
}

TEST(Interpret, OutArgumentsThroughSwizzlesAndDynamicElements) {
  Program p = compile_ok("void set2(out vec2 v, float x) { v = vec2(x, x + 1.0); }\n"
                         "void twice(inout float x) { x *= 2.0; }\n" +
                         shader("vec4 c = vec4(0.0); set2(c.wy, 3.0); float a[3] = float[3](1.0, 2.0, 3.0);\n"
                                "int k = int(iTime); twice(a[k]); mat3 m = mat3(1.0); m[k][k - 1] = 7.0;\n"
                                "fragColor = vec4(c.w + c.y * 10.0, a[0] + a[1] * 10.0 + a[2] * 100.0, m[1][0], m[2][1]);"));
  // c.w = 3, c.y = 4; k = 1: a = {1, 4, 3}; m[1][0] = 7
  expect_color(run_output(p, {{"iTime", {1.0f}}}), {43, 341, 7, 0});
  // k = 2: a = {1, 2, 6}; m[2][1] = 7
  expect_color(run_output(p, {{"iTime", {2.0f}}}), {43, 621, 0, 7});
}

TEST(Interpret, StructAndArrayEquality) {
  Program p = compile_ok("struct P { vec2 a; int b; };\n" +
                         shader("P x = P(vec2(1.0, iTime), 3); P y = P(vec2(1.0, 2.0), 3);\n"
                                "float[2] u = float[2](iTime, 1.0); float[2] w = float[2](2.0, 1.0);\n"
                                "fragColor = vec4(x == y ? 1.0 : 0.0, x != y ? 1.0 : 0.0, u == w ? 1.0 : 0.0, 0.0);"));
  expect_color(run_output(p, {{"iTime", {2.0f}}}), {1, 0, 1, 0});
  expect_color(run_output(p, {{"iTime", {3.0f}}}), {0, 1, 0, 0});
}

TEST(Interpret, NestedLoopsWithContinueAndReturnInsideIf) {
  Program p = compile_ok("float search(float limit) {\n"
                         "  float acc = 0.0;\n"
                         "  for (int i = 0; i < 4; i++) {\n"
                         "    for (int j = 0; j < 4; j++) {\n"
                         "      if (j > i) continue;\n"
                         "      acc += float(i * 4 + j);\n"
                         "      if (acc > limit) { return acc + 1000.0; }\n"
                         "    }\n"
                         "  }\n"
                         "  return acc;\n}\n" +
                         shader("fragColor = vec4(search(iTime));"));
  // Sum over j <= i of (4i + j): 0 | 4 5 | 8 9 10 | 12 13 14 15 = 90 in total.
  EXPECT_FLOAT_EQ(run_output(p, {{"iTime", {1000.0f}}})[0], 90.0f);
  // Running sums 0 4 9 17 26 36 ... first above 20 is 26.
  EXPECT_FLOAT_EQ(run_output(p, {{"iTime", {20.0f}}})[0], 1026.0f);
}


TEST(Interpret, ShadertoyStyleDeclarationsCompileUnchanged) {
  // #version, precision (global and local), redeclared uniforms, unsized const arrays,
  // multi-declarators, else-if chains, comma in for, k++ + ++k, `return;` in void.
  Program p = compile_ok(R"glsl(#version 300 es
precision highp float;
uniform vec3 iResolution;
uniform float iTime;
uniform sampler2D iChannel0;
const vec3 pal[] = vec3[](vec3(1.0), vec3(0.5), vec3(0.25));
struct Ray { vec3 o, d; };
Ray gray = Ray(vec3(0.0), vec3(0.0, 0.0, 1.0));
float a[2], b;
vec3 shade(Ray r) { if (r.d.z > 0.5) return pal[1]; else if (r.d.z > 0.0) return pal[2]; else return pal[0]; }
void nothing() { return; }
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  precision mediump float;
  vec3[3] arr;
  for (int i = 0, j = 2; i < 3; i++, j--) arr[i] = pal[j];
  int k = 1;
  int x = k++ + ++k;
  nothing();
  highp vec2 uv = fragCoord.xy / iResolution.xy;
  fragColor.rgb = shade(gray) + arr[0] * float(x) + texture(iChannel0, uv).rgb;
  fragColor.a = float(pal.length());
}
)glsl");
  // shade(gray) = pal[1] = 0.5; arr[0] = pal[2] = 0.25; x = 1 + 3; texture reads 0 here.
  expect_color(run_output(p, {{"iResolution", {64, 64, 1}}}), {1.5f, 1.5f, 1.5f, 3.0f});
  EXPECT_EQ(p.textures_used, std::vector<int>{0});
}


TEST(Interpret, EarlyReturnFromMainImageKeepsTheColourWritten) {
  Program p = compile_ok(shader("fragColor = vec4(0.25);\n"
                                "if (iTime > 1.0) { fragColor = vec4(1.0); return; }\n"
                                "for (int i = 0; i < 3; i++) {\n"
                                "  switch (i) { case 1: if (iTime < 0.0) return; break; default: fragColor.x += 1.0; }\n"
                                "}\n"
                                "fragColor.y = 7.0;"));
  expect_color(run_output(p, {{"iTime", {2.0f}}}), {1, 1, 1, 1});
  expect_color(run_output(p, {{"iTime", {0.5f}}}), {2.25f, 7, 0.25f, 0.25f});
  expect_color(run_output(p, {{"iTime", {-1.0f}}}), {1.25f, 0.25f, 0.25f, 0.25f});
}


TEST(Interpret, OutParameterKeepsValueWrittenBeforeAnEarlyReturn) {
  Program p = compile_ok("void f(out float y, inout float z, float c) { y = 1.0; z += 1.0; if (c > 0.0) return; y = 2.0; z *= 10.0; }\n" +
                         shader("float y = 0.0, z = 1.0; f(y, z, iTime); fragColor = vec4(y, z, 0.0, 0.0);"));
  expect_color(run_output(p, {{"iTime", {1.0f}}}), {1, 2, 0, 0});
  expect_color(run_output(p, {{"iTime", {-1.0f}}}), {2, 20, 0, 0});
}

}  // namespace
}  // namespace st::test
