// The whole diagnostic (message, source line and caret) for each class of user error,
// including "did you mean" suggestions and several errors reported in one run.
#include <gtest/gtest.h>

#include "tests/compiler/compile_helpers.h"

namespace st::test {
namespace {

struct ErrorCase {
  const char* name;
  const char* source;
  const char* diagnostics;
};

const ErrorCase kCases[] = {
    {"undeclared",
     R"glsl(void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec3 colour = vec3(1.0);
  fragColor = vec4(color, 1.0);
}
)glsl",
     R"diag(test.glsl:3:20: error: undeclared identifier 'color'; did you mean 'colour'?
    fragColor = vec4(color, 1.0);
                     ^
)diag"},
    {"unknown_fn",
     R"glsl(void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float d = lenght(fragCoord);
  fragColor = vec4(d);
}
)glsl",
     R"diag(test.glsl:2:13: error: unknown function 'lenght'; did you mean 'length'?
    float d = lenght(fragCoord);
              ^
)diag"},
    {"field",
     R"glsl(struct S { float radius; };
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  S s = S(1.0);
  fragColor = vec4(s.radus);
}
)glsl",
     R"diag(test.glsl:4:22: error: struct 'S' has no field 'radus'; did you mean 'radius'?
    fragColor = vec4(s.radus);
                       ^
)diag"},
    {"int_float",
     R"glsl(void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float x = 1;
  fragColor = vec4(x);
}
)glsl",
     R"diag(test.glsl:2:13: error: cannot initialize 'x' of type 'float' with a value of type 'int' (GLSL ES 3.00 has no implicit int-to-float conversion; write a float literal like 1.0 or use float(...))
    float x = 1;
              ^
)diag"},
    {"int_plus_float",
     R"glsl(void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float x = 2.0 * 3;
  fragColor = vec4(x);
}
)glsl",
     R"diag(test.glsl:2:17: error: invalid operands to '*': 'float' and 'int' (GLSL ES 3.00 has no implicit conversions: use float(...), int(...) or a literal of the right type such as 1.0)
    float x = 2.0 * 3;
                  ^
)diag"},
    {"missing_semi",
     R"glsl(void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float x = 1.0
  fragColor = vec4(x);
}
)glsl",
     R"diag(test.glsl:2:16: error: expected ';' after declaration
    float x = 1.0
                 ^
)diag"},
    {"recursion",
     R"glsl(float f(float x) { return x < 1.0 ? x : f(x - 1.0); }
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  fragColor = vec4(f(3.0));
}
)glsl",
     R"diag(test.glsl:1:41: error: recursive call to 'f': GLSL does not allow recursion
  float f(float x) { return x < 1.0 ? x : f(x - 1.0); }
                                          ^
)diag"},
    {"dfdx_of_a_ray",
     R"glsl(in vec3 rayDir;
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float d = dFdx(rayDir.x);
  fragColor = vec4(d);
}
)glsl",
     R"diag(test.glsl:3:13: error: 'dFdx' of a value that depends on 'rayDir' is not supported: the renderer computes it for each pixel, and its value at the neighbouring pixel is not known to the shader
    float d = dFdx(rayDir.x);
              ^
)diag"},
    {"fma_is_not_es_300",
     R"glsl(void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  fragColor = vec4(fma(fragCoord.x, 2.0, 1.0));
}
)glsl",
     R"diag(test.glsl:2:20: error: built-in 'fma' is not in GLSL ES 3.00 (Shadertoy's WebGL 2 language; ES 3.20 added it)
    fragColor = vec4(fma(fragCoord.x, 2.0, 1.0));
                     ^
)diag"},
    {"non_square_matrix",
     R"glsl(void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  mat2x3 m = mat2x3(1.0);
  fragColor = vec4(m[0], 1.0);
}
)glsl",
     R"diag(test.glsl:2:3: error: non-square matrix type 'mat2x3' is not supported (square matrices mat2, mat3, mat4 are)
    mat2x3 m = mat2x3(1.0);
    ^
)diag"},
    {"texture2D_is_es_100",
     R"glsl(void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  fragColor = texture2D(iChannel0, fragCoord);
}
)glsl",
     R"diag(test.glsl:2:15: error: built-in 'texture2D' is GLSL ES 1.00's name; in GLSL ES 3.00 it is texture(sampler, uv)
    fragColor = texture2D(iChannel0, fragCoord);
                ^
)diag"},
    {"texture_grad",
     R"glsl(void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  fragColor = textureGrad(iChannel0, fragCoord, vec2(1.0), vec2(1.0));
}
)glsl",
     R"diag(test.glsl:2:15: error: built-in 'textureGrad' is not supported (the texture functions: texture, textureLod, textureProj, textureOffset, texelFetch, textureSize)
    fragColor = textureGrad(iChannel0, fragCoord, vec2(1.0), vec2(1.0));
                ^
)diag"},
    {"discard",
     R"glsl(void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  if (fragCoord.x > 1.0) discard;
  fragColor = vec4(1.0);
}
)glsl",
     R"diag(test.glsl:2:26: error: 'discard' is not supported: every pixel must produce a colour and a full trace
    if (fragCoord.x > 1.0) discard;
                           ^
)diag"},
    {"no_pragma",
     R"glsl(void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float t = 0.0;
  while (t < iTime) t += 0.5;
  fragColor = vec4(t);
}
)glsl",
     R"diag(test.glsl:3:12: error: loop condition is not a compile-time constant and bounds no counter; add '#pragma shadetrace loop_max N' before the loop to unroll it at most N times
    while (t < iTime) t += 0.5;
             ^
)diag"},
    {"literal_conjunct_bounds_nothing",
     R"glsl(void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float t = 0.0;
  while (true && t < iTime) t += 0.5;
  fragColor = vec4(t);
}
)glsl",
     R"diag(test.glsl:3:15: error: loop condition is not a compile-time constant and bounds no counter; add '#pragma shadetrace loop_max N' before the loop to unroll it at most N times
    while (true && t < iTime) t += 0.5;
                ^
)diag"},
    {"forever",
     R"glsl(void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float t = 0.0;
  for (;;) { t += 1.0; if (t > iTime) break; }
  fragColor = vec4(t);
}
)glsl",
     R"diag(test.glsl:3:3: error: loop has no bound the compiler can unroll; add '#pragma shadetrace loop_max N' before it
    for (;;) { t += 1.0; if (t > iTime) break; }
    ^
)diag"},
    {"no_entry",
     R"glsl(void main() {
}
)glsl",
     R"diag(test.glsl: error: no entry point: expected 'void mainImage(out vec4 fragColor, in vec2 fragCoord)'
)diag"},
    {"multi",
     R"glsl(void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float a = foo;
  int b = 1.5;
  vec2 c = vec3(1.0);
  fragColor = vec4(a);
}
)glsl",
     R"diag(test.glsl:2:13: error: undeclared identifier 'foo'
    float a = foo;
              ^
test.glsl:3:11: error: cannot initialize 'b' of type 'int' with a value of type 'float'
    int b = 1.5;
            ^
test.glsl:4:12: error: cannot initialize 'c' of type 'vec2' with a value of type 'vec3'
    vec2 c = vec3(1.0);
             ^
)diag"},
    {"syntax_multi",
     R"glsl(void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float a = (1.0;
  float b = 2.0 +;
  fragColor = vec4(a b);
}
)glsl",
     R"diag(test.glsl:2:17: error: expected ')' to close '(', found ';'
    float a = (1.0;
                  ^
test.glsl:3:18: error: expected an expression, found ';'
    float b = 2.0 +;
                   ^
test.glsl:4:22: error: expected ')' to close the argument list, found 'b'
    fragColor = vec4(a b);
                       ^
)diag"},
    {"const_assign",
     R"glsl(const float k = 1.0;
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  k = 2.0;
  iTime = 1.0;
  fragColor = vec4(k);
}
)glsl",
     R"diag(test.glsl:3:3: error: cannot assign to 'k': it is read-only
    k = 2.0;
    ^
test.glsl:4:3: error: cannot assign to 'iTime': it is an input
    iTime = 1.0;
    ^
)diag"},
    {"overload",
     R"glsl(float f(float x) { return x; }
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  fragColor = vec4(f(1));
}
)glsl",
     R"diag(test.glsl:3:20: error: no matching function for call to 'f(int)'; candidates: f(float)
    fragColor = vec4(f(1));
                     ^
)diag"},
    {"swizzle",
     R"glsl(void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 v = vec2(1.0);
  fragColor = vec4(v.xyz, 1.0);
}
)glsl",
     R"diag(test.glsl:3:22: error: swizzle 'xyz' reads component 'z' of a 2-component vector
    fragColor = vec4(v.xyz, 1.0);
                       ^
)diag"},
    {"index_range",
     R"glsl(void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float a[3];
  a[3] = 1.0;
  fragColor = vec4(a[0]);
}
)glsl",
     R"diag(test.glsl:3:5: error: index 3 is out of range for 'float[3]'
    a[3] = 1.0;
      ^
)diag"},
    {"bad_pragma",
     R"glsl(#pragma shadetrace loop_max many
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  fragColor = vec4(1.0);
}
)glsl",
     R"diag(test.glsl:1:1: error: expected '#pragma shadetrace loop_max N' with 1 <= N <= 65536
  #pragma shadetrace loop_max many
  ^
)diag"},
    {"pp_error",
     R"glsl(#if 1
#define X 2
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  fragColor = vec4(1.0);
}
)glsl",
     R"diag(test.glsl:1:1: error: unterminated #if (missing #endif)
  #if 1
  ^
)diag"},
    {"macro_args",
     R"glsl(#define F(a, b) ((a) + (b))
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  fragColor = vec4(F(1.0));
}
)glsl",
     R"diag(test.glsl:3:20: error: macro 'F' takes 2 arguments, 1 given
    fragColor = vec4(F(1.0));
                     ^
)diag"},
    {"return_type",
     R"glsl(float f() { return vec2(1.0); }
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  fragColor = vec4(f());
}
)glsl",
     R"diag(test.glsl:1:20: error: function 'f' returns 'float', but this returns 'vec2'
  float f() { return vec2(1.0); }
                     ^
)diag"},
    {"out_arg",
     R"glsl(void g(out float x) { x = 1.0; }
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  g(2.0);
  fragColor = vec4(1.0);
}
)glsl",
     R"diag(test.glsl:3:5: error: argument 1 of 'g' is an 'out' parameter and needs an assignable variable
    g(2.0);
      ^
)diag"},
    {"cond_type",
     R"glsl(void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  if (fragCoord.x) fragColor = vec4(1.0);
}
)glsl",
     R"diag(test.glsl:2:17: error: if condition must be a bool, found 'float'
    if (fragCoord.x) fragColor = vec4(1.0);
                  ^
)diag"},
    {"break_outside",
     R"glsl(void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  break;
}
)glsl",
     R"diag(test.glsl:2:3: error: 'break' outside a loop or switch
    break;
    ^
)diag"},
    {"redefinition",
     R"glsl(void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float a = 1.0;
  float a = 2.0;
  fragColor = vec4(a);
}
)glsl",
     R"diag(test.glsl:3:9: error: redefinition of 'a'
    float a = 2.0;
          ^
)diag"},
    {"builtin_overload",
     R"glsl(void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  fragColor = vec4(mix(1.0, 2.0, 1));
}
)glsl",
     R"diag(test.glsl:2:20: error: no matching overload of built-in 'mix(float, float, int)'
    fragColor = vec4(mix(1.0, 2.0, 1));
                     ^
)diag"},
    {"unterminated_comment",
     R"glsl(void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  fragColor = vec4(1.0); /* oops
}
)glsl",
     R"diag(test.glsl:2:26: error: unterminated /* comment
    fragColor = vec4(1.0); /* oops
                           ^
test.glsl:1:55: error: unterminated block: missing '}'
  void mainImage(out vec4 fragColor, in vec2 fragCoord) {
                                                        ^
)diag"},
    {"unused_fn_error",
     R"glsl(float unused(float x) { return x + true; }
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  fragColor = vec4(1.0);
}
)glsl",
     R"diag(test.glsl:1:34: error: invalid operands to '+': 'float' and 'bool'
  float unused(float x) { return x + true; }
                                   ^
)diag"},
    {"unknown_in",
     R"glsl(in vec3 rayDirection;
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  fragColor = vec4(rayDirection, 1.0);
}
)glsl",
     R"diag(test.glsl:1:9: error: unknown per-pixel input 'rayDirection'; the renderer provides rayOrigin, rayDir, hitMask, hitPosition, hitNormal, hitUV, hitDistance, lightDir
  in vec3 rayDirection;
          ^
)diag"},
};

class Diagnostics : public ::testing::TestWithParam<ErrorCase> {};

TEST_P(Diagnostics, WholeMessageWithCaret) {
  const ErrorCase& c = GetParam();
  CompileResult r = compile_source(c.source, "test.glsl");
  EXPECT_FALSE(r.ok());
  EXPECT_FALSE(r.program.has_value());
  EXPECT_EQ(r.format_diagnostics(), c.diagnostics);
}

INSTANTIATE_TEST_SUITE_P(ErrorClasses, Diagnostics, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<ErrorCase>& info) { return std::string(info.param.name); });

TEST(DiagnosticsCap, StopsAfterMaxErrors) {
  std::string body;
  for (int i = 0; i < 50; ++i) body += "  float v" + std::to_string(i) + " = undefined_thing;\n";
  CompileOptions options;
  options.max_errors = 5;
  CompileResult r = compile_source(shader(body + "fragColor = vec4(1.0);"), "test.glsl", options);
  ASSERT_FALSE(r.ok());
  int errors = 0;
  for (const Diagnostic& d : r.diagnostics) errors += d.severity == Diagnostic::Severity::Error;
  EXPECT_EQ(errors, 5);
  EXPECT_NE(r.format_diagnostics().find("too many errors (5), stopping"), std::string::npos);
}

TEST(DiagnosticsCap, ErrorInsideUnrolledLoopReportedOnce) {
  CompileResult r = compile_source(shader("float s = 0.0;\nfor (int i = 0; i < 100; i++) { s += i; }\nfragColor = vec4(s);"),
                                   "test.glsl");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.diagnostics.size(), 1u) << r.format_diagnostics();
}

TEST(DiagnosticsCap, MissingFileIsOneDiagnostic) {
  CompileResult r = compile_file("/nonexistent/dir/shader.glsl");
  ASSERT_EQ(r.diagnostics.size(), 1u);
  EXPECT_EQ(r.format_diagnostics(), "/nonexistent/dir/shader.glsl: error: cannot open shader file '/nonexistent/dir/shader.glsl': no such file\n");
}

TEST(DidYouMean, SuggestsOnlyCloseNames) {
  EXPECT_NE(diagnostics_of(shader("fragColor = vec4(nromalize(vec3(1.0)), 1.0);")).find("did you mean 'normalize'?"),
            std::string::npos);
  EXPECT_NE(diagnostics_of(shader("float brightness = 1.0; fragColor = vec4(brightnes);")).find("did you mean 'brightness'?"),
            std::string::npos);
  // Nothing close: no suggestion.
  EXPECT_EQ(diagnostics_of(shader("fragColor = vec4(qqqqqqqq);")).find("did you mean"), std::string::npos);
}


TEST(DidYouMean, UnknownTypeNames) {
  EXPECT_EQ(diagnostics_of("vect3 f(float x) { return vec3(x); }\n" + shader("  flaot a = 1.0;\n  fragColor = vec4(a);")),
            "test.glsl:1:1: error: unknown type 'vect3'; did you mean 'vec3'?\n"
            "  vect3 f(float x) { return vec3(x); }\n"
            "  ^\n"
            "test.glsl:3:3: error: unknown type 'flaot'; did you mean 'float'?\n"
            "    flaot a = 1.0;\n"
            "    ^\n");
}


TEST(DidYouMean, GlBuiltinsAndMissingUniformsGetTargetedHints) {
  EXPECT_NE(diagnostics_of(shader("fragColor = vec4(gl_FragCoord.xy, 0.0, 1.0);"))
                .find("'gl_FragCoord' is not available: use mainImage's fragCoord parameter"),
            std::string::npos);
  EXPECT_NE(diagnostics_of(shader("fragColor = iDate;")).find("uniform 'iDate' is not provided by the renderer"),
            std::string::npos);
}

}  // namespace
}  // namespace st::test
