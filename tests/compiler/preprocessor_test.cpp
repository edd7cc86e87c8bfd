// Lexer and preprocessor: tokens, literals, comments, macros and conditionals.
#include <gtest/gtest.h>

#include "compiler/lexer.h"
#include "compiler/preprocessor.h"
#include "tests/compiler/compile_helpers.h"

namespace st::test {
namespace {

std::string joined(const std::vector<Token>& toks) {
  std::string s;
  for (const Token& t : toks) {
    if (t.kind == Tok::End) break;
    if (!s.empty()) s += ' ';
    s += t.kind == Tok::Pragma ? "<pragma " + t.text + ">" : t.text;
  }
  return s;
}

std::string pp(const std::string& src, std::string* diags = nullptr,
               std::vector<std::pair<std::string, std::string>> defines = {}) {
  DiagnosticSink sink("t.glsl", src, 50);
  std::string out;
  try {
    out = joined(preprocess(lex(src, 0, sink), defines, sink));
  } catch (const CompileAbort&) {
  }
  CompileResult r;
  r.diagnostics = sink.take();
  if (diags) *diags = r.format_diagnostics();
  else EXPECT_TRUE(r.diagnostics.empty()) << r.format_diagnostics();
  return out;
}

TEST(Lexer, TokensLiteralsAndComments) {
  DiagnosticSink sink("t.glsl", "", 10);
  std::vector<Token> t = lex("a+=1.5e3f; // c\n/* x\n y */ 0x1Fu >>= .5 b", 0, sink);
  ASSERT_EQ(t.size(), 9u);
  EXPECT_EQ(t[0].text, "a");
  EXPECT_TRUE(t[1].is("+="));
  EXPECT_EQ(t[2].kind, Tok::Float);
  EXPECT_EQ(t[2].text, "1.5e3");
  EXPECT_EQ(t[4].kind, Tok::Uint);
  EXPECT_EQ(t[4].text, "0x1F");
  EXPECT_TRUE(t[4].line_start);
  EXPECT_EQ(t[4].loc.line, 3u);
  EXPECT_EQ(t[4].loc.col, 7u);
  EXPECT_TRUE(t[5].is(">>="));
  EXPECT_EQ(t[6].kind, Tok::Float);
  EXPECT_EQ(t[8].kind, Tok::End);
  EXPECT_EQ(sink.error_count(), 0);
}

TEST(Preprocessor, ObjectAndFunctionLikeMacros) {
  EXPECT_EQ(pp("#define N 4\n#define ADD(a, b) ((a) + (b))\nADD(N, x * 2)"), "( ( 4 ) + ( x * 2 ) )");
  EXPECT_EQ(pp("#define F(x) x x\n#define G F\nG(1)"), "1 1");
  EXPECT_EQ(pp("#define CAT(a, b) a ## b\nCAT(vec, 3)(1.0)"), "vec3 ( 1.0 )");
  EXPECT_EQ(pp("#define F (x)\nF"), "( x )");  // space before '(': object-like
  EXPECT_EQ(pp("#define A 1\n#undef A\nA"), "A");
  EXPECT_EQ(pp("#define LONG 1 + \\\n 2\nLONG"), "1 + 2");
  EXPECT_EQ(pp("#define SELF SELF + 1\nSELF"), "SELF + 1");
  EXPECT_EQ(pp("#define F(x) (x)\nF(\n  a\n  )"), "( a )");  // arguments across lines
}

TEST(Preprocessor, Conditionals) {
  EXPECT_EQ(pp("#if 1 + 1 == 2 && !defined(X)\na\n#elif 1\nb\n#else\nc\n#endif"), "a");
  EXPECT_EQ(pp("#define X\n#ifdef X\na\n#endif\n#ifndef X\nb\n#endif"), "a");
  EXPECT_EQ(pp("#if 0\n#if 1\na\n#endif\n#elif defined X\nb\n#else\nc\n#endif"), "c");
  EXPECT_EQ(pp("#define V 3\n#if V > 2 ? (V << 1) == 6 : 0\nyes\n#endif"), "yes");
  EXPECT_EQ(pp("#if GL_ES && __VERSION__ >= 300\nes\n#endif"), "es");
  EXPECT_EQ(pp("#if UNDEFINED_NAME\na\n#else\nb\n#endif"), "b");
  EXPECT_EQ(pp("#ifdef Q\nq\n#endif", nullptr, {{"Q", "1"}}), "q");
}

TEST(Preprocessor, IgnoredDirectivesAndPragmas) {
  EXPECT_EQ(pp("#version 300 es\n#extension GL_OES_standard_derivatives : enable\n#line 10\nprecision highp float;"),
            "precision highp float ;");
  EXPECT_EQ(pp("#pragma optimize(on)\n#pragma shadetrace loop_max 12\nfor"), "<pragma loop_max 12> for");
}

TEST(Preprocessor, Errors) {
  std::string d;
  pp("#endif\n", &d);
  EXPECT_EQ(d, "t.glsl:1:2: error: #endif without #if\n  #endif\n   ^\n");
  pp("#if 1 +\n#endif\n", &d);
  EXPECT_NE(d.find("incomplete #if expression"), std::string::npos);
  pp("#if 1 / 0\n#endif\n", &d);
  EXPECT_NE(d.find("division by zero in #if expression"), std::string::npos);
  pp("#foo\n", &d);
  EXPECT_EQ(d, "t.glsl:1:2: error: unknown preprocessor directive '#foo'\n  #foo\n   ^\n");
  pp("#error custom message\n", &d);
  EXPECT_EQ(d, "t.glsl:1:1: error: #error custom message\n  #error custom message\n  ^\n");
  pp("#define F(a) a\nF(1, 2)\n", &d);
  EXPECT_NE(d.find("macro 'F' takes 1 argument, 2 given"), std::string::npos);
  pp("#else\n", &d);
  EXPECT_NE(d.find("#else without #if"), std::string::npos);
  pp("#if 1\n#else\n#else\n#endif\n", &d);
  EXPECT_NE(d.find("#else after #else"), std::string::npos);
  for (const char* name : {"", "1X", "A-B"}) {
    pp("float x;\n", &d, {{name, "1"}});
    EXPECT_NE(d.find("a macro name must be an identifier"), std::string::npos) << name;
  }
}

TEST(Preprocessor, MacroHeavyShaderRuns) {
  Program p = compile_ok("#define PI 3.14159265\n#define ROT(a) mat2(cos(a), sin(a), -sin(a), cos(a))\n"
                         "#define REPEAT(n) for (int k = 0; k < n; k++)\n#define SAT(x) clamp(x, 0.0, 1.0)\n"
                         "void mainImage(out vec4 fragColor, in vec2 fragCoord) {\n"
                         "  vec2 p = vec2(1.0, 0.0); REPEAT(4) p = ROT(PI / 4.0) * p;\n"
                         "  fragColor = vec4(SAT(p.x + 2.0), p, 1.0);\n}\n");
  // Four eighth-turns: (1, 0) -> (-1, 0).
  expect_near_vec(run_output(p, {}), {1.0f, -1.0f, 0.0f, 1.0f}, 1e-5f);
}

}  // namespace
}  // namespace st::test
