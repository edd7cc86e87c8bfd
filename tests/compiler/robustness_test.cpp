// No input crashes or hangs the compiler: mutated shaders end in diagnostics or success;
// pathological inputs (deep nesting, huge unrolls, exploding macros) end in one clear error.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "compiler/compile.h"
#include "tests/compiler/compile_helpers.h"

namespace st::test {
namespace {

namespace fs = std::filesystem;

// Processor time of this process, not wall time: the bounds below guard against runaway
// (exponential) work, and other processes on a loaded machine must not fail them.
double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}
double seconds_since(double t0) { return cpu_seconds() - t0; }

std::vector<std::string> seed_shaders() {
  std::vector<std::string> seeds;
  for (const char* dir : {"tests/compiler/golden"}) {
    fs::path d = fs::path(SHADETRACE_SOURCE_DIR) / dir;
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(d))
      if (e.path().extension() == ".glsl") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const fs::path& f : files) {
      std::ifstream in(f);
      std::ostringstream ss;
      ss << in.rdbuf();
      seeds.push_back(ss.str());
    }
  }
  return seeds;
}

// Checks a compile result is coherent: errors and no program, or a well-formed program.
void expect_coherent(const CompileResult& r, const std::string& src) {
  bool has_error = false;
  for (const Diagnostic& d : r.diagnostics) has_error |= d.severity == Diagnostic::Severity::Error;
  ASSERT_EQ(r.program.has_value(), !has_error) << src;
  if (!r.program) {
    ASSERT_FALSE(r.format_diagnostics().empty());
    return;
  }
  const Graph& g = r.program->graph;
  for (NodeId id = 0; id < g.size(); ++id)
    for (int i = 0; i < g[id].num_args; ++i) ASSERT_LT(g[id].arg(i), id) << "operand after its user\n" << src;
  ASSERT_FALSE(r.program->outputs.empty());
  for (const Output& o : r.program->outputs)
    for (NodeId c : o.components) ASSERT_LT(c, g.size());
}

TEST(Robustness, MutatedShadersEndInDiagnosticsOrSuccess) {
  std::vector<std::string> seeds = seed_shaders();
  ASSERT_GE(seeds.size(), 5u);
  std::mt19937 rng(1234);
  const std::string alphabet = "{}()[];,.+-*/%<>=!&|^~?:#\\\"' \n\t0123456789.eEuUfxyzabcdw_";
  const char* words[] = {"for", "while", "if", "else", "return", "break", "continue", "struct", "vec3", "float",
                         "int", "mat4", "#define", "#if", "#endif", "inout", "out", "const", "switch", "case",
                         "mainImage", "1e38", "0x7fffffff", "99999", "discard", "texture", "iChannel0"};
  CompileOptions options;
  options.node_budget = 200'000;
  auto start = cpu_seconds();
  int cases = 0, successes = 0;
  for (int iter = 0; iter < 4000; ++iter) {
    std::string s = seeds[size_t(iter) % seeds.size()];
    int edits = 1 + int(rng() % 3);
    for (int e = 0; e < edits && !s.empty(); ++e) {
      size_t pos = rng() % s.size();
      switch (rng() % 4) {
        case 0: s.erase(pos, 1 + rng() % 8); break;                          // deletion
        case 1: s.insert(pos, 1, alphabet[rng() % alphabet.size()]); break;  // insertion
        case 2: s[pos] = char(s[pos] ^ (1 << (rng() % 8))); break;           // bit flip
        case 3: s.insert(pos, std::string(" ") + words[rng() % std::size(words)] + " "); break;
      }
    }
    CompileResult r = compile_source(s, "mutant.glsl", options);
    expect_coherent(r, s);
    if (HasFatalFailure()) return;
    ++cases;
    successes += r.ok();
  }
  double secs = seconds_since(start);
  std::printf("mutation cases: %d (%d compiled, %d rejected) in %.2f s\n", cases, successes, cases - successes, secs);
  EXPECT_LT(secs, 20.0);
  EXPECT_GT(successes, 0);
  EXPECT_GT(cases - successes, cases / 2);
}

std::string first_error(const std::string& src, const CompileOptions& options = {}) {
  CompileResult r = compile_source(src, "test.glsl", options);
  EXPECT_FALSE(r.ok());
  for (const Diagnostic& d : r.diagnostics)
    if (d.severity == Diagnostic::Severity::Error) return d.message;
  return "";
}

TEST(Robustness, DeepParenthesesAreANestingError) {
  std::string e(100000, '(');
  e += "1.0";
  e += std::string(100000, ')');
  EXPECT_NE(first_error(shader("float x = " + e + "; fragColor = vec4(x);")).find("nesting too deep"), std::string::npos);
}

TEST(Robustness, DeepBlocksAndLongChainsAreANestingError) {
  std::string blocks = std::string(50000, '{') + std::string(50000, '}');
  EXPECT_NE(first_error(shader(blocks + " fragColor = vec4(1.0);")).find("nesting too deep"), std::string::npos);
  std::string sum = "1.0";
  for (int i = 0; i < 50000; ++i) sum += " + 1.0";
  EXPECT_NE(first_error(shader("float x = " + sum + "; fragColor = vec4(x);")).find("nesting too deep"), std::string::npos);
  std::string ifs;
  for (int i = 0; i < 20000; ++i) ifs += "if (fragCoord.x > 1.0) ";
  EXPECT_NE(first_error(shader(ifs + "fragColor = vec4(1.0);")).find("nesting too deep"), std::string::npos);
}

TEST(Robustness, HugeUnrollEndsInAClearError) {
  auto t0 = cpu_seconds();
  EXPECT_NE(first_error(shader("float s = fragCoord.x; for (int i = 0; i < 100000000; i++) { s += 0.5; }\n"
                               "fragColor = vec4(s);"))
                .find("more than 65536 iterations"),
            std::string::npos);
  CompileOptions small;
  small.node_budget = 100'000;
  EXPECT_NE(first_error(shader("float s = fragCoord.x; for (int i = 0; i < 1000; i++) for (int j = 0; j < 1000; j++)\n"
                               "  s = sin(s + float(j));\nfragColor = vec4(s);"),
                        small)
                .find("program too large: more than 100000 graph nodes"),
            std::string::npos);
  // Nested constant loops that create no nodes still stop at the total iteration limit.
  EXPECT_NE(first_error(shader("int s = 0; for (int i = 0; i < 60000; i++) for (int j = 0; j < 60000; j++) s ^= j;\n"
                               "fragColor = vec4(float(s));"))
                .find("iterations in total"),
            std::string::npos);
  EXPECT_LT(seconds_since(t0), 10.0);
}

TEST(Robustness, ExplodingAndRecursiveMacros) {
  std::string defs = "#define X0 1.0\n";
  for (int i = 1; i <= 40; ++i)
    defs += "#define X" + std::to_string(i) + " X" + std::to_string(i - 1) + " + X" + std::to_string(i - 1) + "\n";
  EXPECT_NE(first_error(defs + shader("float x = X40; fragColor = vec4(x);")).find("macro expansion produces more than"),
            std::string::npos);
  // A self-referential macro expands once (as in C) and then fails to type-check normally.
  CompileResult r = compile_source("#define A A + 1.0\n" + shader("float A_ = 0.0; fragColor = vec4(A);"), "test.glsl");
  EXPECT_FALSE(r.ok());
  std::string deep_if;
  for (int i = 0; i < 5000; ++i) deep_if += "#if 1\n";
  EXPECT_NE(first_error(deep_if + shader("fragColor = vec4(1.0);")).find("#if nesting too deep"), std::string::npos);
}

TEST(Robustness, DeepCallChainIsAnError) {
  std::string src = "float f0(float x) { return x + 1.0; }\n";
  for (int i = 1; i < 100; ++i)
    src += "float f" + std::to_string(i) + "(float x) { return f" + std::to_string(i - 1) + "(x) * 0.5; }\n";
  EXPECT_NE(first_error(src + shader("fragColor = vec4(f99(fragCoord.x));")).find("function calls nested more than"),
            std::string::npos);
}


// f_i(x) = f_{i-1}(x) + f_{i-1}(x): 2^40 inlined calls if each call were lowered anew.
std::string doubling_chain(int levels, const std::string& f0_body) {
  std::string src = "float g = 0.0;\nfloat f0(float x) { " + f0_body + " }\n";
  for (int i = 1; i <= levels; ++i)
    src += "float f" + std::to_string(i) + "(float x) { return f" + std::to_string(i - 1) + "(x) + f" +
           std::to_string(i - 1) + "(x); }\n";
  return src + shader("fragColor = vec4(f" + std::to_string(levels) + "(fragCoord.x * iTime), g, 0.0, 1.0);");
}

TEST(Robustness, MultiplyingCallChainOfPureFunctionsIsLinear) {
  const auto t0 = cpu_seconds();
  const Program p = compile_ok(doubling_chain(40, "return x * 1.5 + 0.25;"));
  EXPECT_LT(seconds_since(t0), 1.0);
  EXPECT_LT(p.graph.size(), 200u);
  const std::vector<float> c = run_output(p, {{"fragCoord", {2.0f, 0.0f}}, {"iTime", {0.5f}}});
  ASSERT_EQ(c.size(), 4u);
  EXPECT_FLOAT_EQ(c[0], std::ldexp(1.75f, 40));
}

TEST(Robustness, MultiplyingCallChainThatWritesAGlobalStopsAtTheInlineLimit) {
  // A global written by every call makes each call's lowering differ: nothing is reused.
  const auto t0 = cpu_seconds();
  EXPECT_NE(first_error(doubling_chain(40, "g += 1.0; return x;")).find("function calls inlined"), std::string::npos);
  EXPECT_LT(seconds_since(t0), 2.0);
}

// Reusing a call's lowering must not change what any call computes: not across different
// masks (a call in one branch and the same call in another), not for a function that writes a
// global (each call's write happens), not when the globals it reads have changed in between.
TEST(Robustness, ReusedCallsKeepTheirMeaning) {
  const std::string src =
      "float g = 1.0;\n"
      "float pick(float x) { if (x > 0.5) return 10.0 * g; return 20.0 * g; }\n"
      "float bump(float x) { g += 1.0; return x; }\n" +
      shader(
          "float x = fragCoord.x;\n"
          "float a = 0.0, b = 0.0;\n"
          "if (fragCoord.y > 0.5) a = pick(x); else b = pick(x);\n"
          "float before = pick(x);\n"
          "bump(x); bump(x);\n"
          "float after = pick(x);\n"
          "fragColor = vec4(a + b, before, after, g);");
  const Program p = compile_ok(src);
  for (float x : {0.0f, 1.0f})
    for (float y : {0.0f, 1.0f}) {
      SCOPED_TRACE("x " + std::to_string(x) + " y " + std::to_string(y));
      const std::vector<float> c = run_output(p, {{"fragCoord", {x, y}}});
      ASSERT_EQ(c.size(), 4u);
      const float picked = x > 0.5f ? 10.0f : 20.0f;
      EXPECT_EQ(c[0], picked);
      EXPECT_EQ(c[1], picked);
      EXPECT_EQ(c[2], 3.0f * picked);
      EXPECT_EQ(c[3], 3.0f);
    }
}

TEST(Robustness, OverlongIdentifiersAreOneErrorAndQuick) {
  const auto t0 = cpu_seconds();
  const std::string huge(1'000'000, 'a');
  EXPECT_NE(first_error(shader("fragColor = vec4(" + huge + ");")).find("GLSL ES allows at most 1024"), std::string::npos);
  // At the limit a name is fine, and a near-miss of a long declared name is still suggested
  // (the suggestion search skips candidates whose length alone rules them out).
  const std::string longest(1024, 'b');
  const std::string near = std::string(1023, 'b') + "c";
  const std::string err = first_error(shader("float " + longest + " = 1.0; fragColor = vec4(" + near + ");"));
  EXPECT_NE(err.find("did you mean '" + longest + "'"), std::string::npos) << err.substr(0, 200);
  EXPECT_LT(seconds_since(t0), 1.0);
}

// GLSL allows CR, LF and CR LF line ends; with CR alone a // comment used to swallow the rest
// of the file ("no entry point").
TEST(Robustness, EveryKindOfLineEndCompiles) {
  const std::string lf = "// a comment\nfloat k = 0.5; // another\n" + shader("fragColor = vec4(k);");
  for (const std::string& end : {std::string("\r"), std::string("\r\n")}) {
    std::string src;
    for (char c : lf) src += c == '\n' ? end : std::string(1, c);
    const CompileResult r = compile_source(src, "test.glsl");
    EXPECT_TRUE(r.ok()) << r.format_diagnostics();
  }
  // Line numbers count CR-only lines too.
  const CompileResult bad = compile_source("float a = 1.0;\rfloat b = ;\r" + shader("fragColor = vec4(a);"), "t.glsl");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.format_diagnostics().find("t.glsl:2:"), std::string::npos) << bad.format_diagnostics();
}

// Pasted from elsewhere: a UTF-8 byte-order mark, CR LF line ends, a #version line and
// precision statements, as a Windows editor or a WebGL page leaves them.
TEST(Robustness, PastedShaderWithByteOrderMarkVersionAndPrecision) {
  const std::string pasted = "\xef\xbb\xbf#version 300 es\r\nprecision highp float;\r\nprecision mediump int;\r\n" +
                             shader("fragColor = vec4(fragCoord.x);");
  const CompileResult r = compile_source(pasted, "pasted.glsl");
  EXPECT_TRUE(r.ok()) << r.format_diagnostics();
  // Positions count from after the mark.
  const CompileResult bad = compile_source("\xef\xbb\xbf" "float b = ;\n" + shader("fragColor = vec4(0.0);"), "t.glsl");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.format_diagnostics().find("t.glsl:1:11:"), std::string::npos) << bad.format_diagnostics();
}

TEST(Robustness, ShaderPathsThatAreNotFiles) {
  for (const char* path : {"/tmp", "/dev/null"}) {
    const CompileResult r = compile_file(path);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.format_diagnostics().find("not a regular file"), std::string::npos) << r.format_diagnostics();
  }
}

// Found by fuzz/frontend_fuzzer (fuzz/regressions/frontend/): a loop whose step does not
// compile never advanced, so it was unrolled to the 65536-iteration limit (seconds under the
// sanitizers) before failing with a second, misleading error.
TEST(Robustness, LoopStepThatDoesNotCompileStopsTheUnrolling) {
  const auto t0 = cpu_seconds();
  const std::string err = diagnostics_of(shader(
      "float t = 0.0;\nfor (int i = 0; i < 3; iif++) { t += fragCoord.x; if (t > iTime) break; }\nfragColor = vec4(t);"));
  EXPECT_NE(err.find("undeclared identifier 'iif'"), std::string::npos) << err;
  EXPECT_EQ(err.find("iterations"), std::string::npos) << err;
  EXPECT_LT(seconds_since(t0), 0.5);
}

// Found by fuzz/frontend_fuzzer: `for (int i = 0; i < 2;);` never steps its counter, and was
// unrolled to the iteration limit (over a second under the sanitizers) before its error. An
// iteration that changes nothing under a condition that stays true is the error at once.
TEST(Robustness, LoopThatChangesNothingIsCaughtAtItsFirstIteration) {
  const auto t0 = cpu_seconds();
  for (const char* body : {"for (int i = 0; i < 2;);\nfragColor = vec4(1.0);",
                           "int i = 0; float s = 0.0;\nwhile (i < 2) { s = s; }\nfragColor = vec4(s);"}) {
    const std::string err = diagnostics_of(shader(body));
    EXPECT_NE(err.find("loop never ends"), std::string::npos) << err;
    EXPECT_EQ(err.find("iterations"), std::string::npos) << err;
  }
  EXPECT_LT(seconds_since(t0), 0.5);
  // A loop that changes something, or that a pragma caps, is no such loop.
  compile_ok(shader("float s = 0.0; for (int i = 0; i < 2;) { s += 1.0; if (s > 3.0) break; }\nfragColor = vec4(s);"));
  compile_ok(shader("int i = 0;\n#pragma shadetrace loop_max 4\nwhile (i < 2) { }\nfragColor = vec4(1.0);"));
  compile_ok(shader("do { } while (false);\nfragColor = vec4(1.0);"));
}

// Every input the front-end fuzzer found slow or reading out of bounds (fuzz/regressions/
// frontend/; scripts/fuzz.sh replays them under AddressSanitizer) now ends, with errors or a
// program, well inside the fuzzer's 2 s under the sanitizers. One of them: a type name and
// an unclosed `[` at the end of the tokens made the parser look one token past the end.
TEST(Robustness, FuzzRegressionsEndQuickly) {
  const fs::path dir = fs::path(SHADETRACE_SOURCE_DIR) / "fuzz/regressions/frontend";
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    SCOPED_TRACE(entry.path().string());
    ++files;
    std::ifstream in(entry.path(), std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    const auto t0 = cpu_seconds();
    expect_coherent(compile_source(text.str(), entry.path().filename().string()), text.str());
    EXPECT_LT(seconds_since(t0), 0.5);
  }
  EXPECT_GE(files, 3);
  EXPECT_FALSE(compile_source("void mainImage(out vec4 c, in vec2 f) { float[", "t.glsl").ok());
}

TEST(Robustness, EmptyAndBinaryInput) {
  EXPECT_NE(first_error("").find("no entry point"), std::string::npos);
  std::string binary;
  std::mt19937 rng(7);
  for (int i = 0; i < 5000; ++i) binary += char(rng() % 256);
  CompileResult r = compile_source(binary, "noise.bin");
  EXPECT_FALSE(r.ok());
  EXPECT_FALSE(r.diagnostics.empty());
}

}  // namespace
}  // namespace st::test
