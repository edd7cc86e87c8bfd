// `shadec check` and `shadec info` end to end (exit codes, output sections, --graph equal
// to graph_to_text). Skipped when the shadec binary has not been built.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "compiler/compile.h"
#include "compiler/graph_text.h"

namespace st {
namespace {

namespace fs = std::filesystem;

struct CliRun {
  int status = -1;
  std::string out;
};

fs::path shadec_path() { return fs::path(SHADETRACE_BINARY_DIR) / "apps" / "shadec"; }

CliRun run(const std::string& args) {
  CliRun r;
  std::string cmd = shadec_path().string() + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

fs::path write_shader(const std::string& name, const std::string& text) {
  fs::path p = fs::temp_directory_path() / ("shadetrace_cli_" + std::to_string(getpid()) + "_" + name);
  std::ofstream(p) << text;
  return p;
}

class ShadecCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(shadec_path())) GTEST_SKIP() << "shadec not built";
  }
};

const char* kGood = "void mainImage(out vec4 fragColor, in vec2 fragCoord) {\n"
                    "  float t = 0.0;\n  for (int i = 0; i < 3; i++) { t += fragCoord.x; if (t > iTime) break; }\n"
                    "  fragColor = vec4(t);\n}\n";

TEST_F(ShadecCli, CheckExitCodes) {
  fs::path good = write_shader("good.glsl", kGood);
  fs::path bad = write_shader("bad.glsl", "void mainImage(out vec4 fragColor, in vec2 fragCoord) {\n  float x = 1;\n  fragColor = vec4(x);\n}\n");
  CliRun ok = run("check " + good.string());
  EXPECT_EQ(ok.status, 0) << ok.out;
  EXPECT_NE(ok.out.find(": ok ("), std::string::npos);
  CliRun fail = run("check " + good.string() + " " + bad.string());
  EXPECT_EQ(fail.status, 3);  // a shader with errors
  EXPECT_NE(fail.out.find(bad.string() + ":2:13: error: cannot initialize 'x' of type 'float'"), std::string::npos) << fail.out;
  CliRun usage = run("check");
  EXPECT_EQ(usage.status, 2);
  CliRun missing = run("check /nonexistent.glsl");
  EXPECT_EQ(missing.status, 1);  // a file that cannot be read
  EXPECT_EQ(run("check " + bad.string() + " /nonexistent.glsl").status, 1);  // the failed read says more
  EXPECT_NE(missing.out.find("cannot open shader file '/nonexistent.glsl'"), std::string::npos);
  fs::path def = write_shader("def.glsl", "void mainImage(out vec4 c, in vec2 p) { c = vec4(float(STEPS)); }\n");
  CliRun defined = run("check -D STEPS=3 " + def.string());
  EXPECT_EQ(defined.status, 0) << defined.out;
  EXPECT_EQ(run("check " + def.string()).status, 3);  // STEPS undefined without -D
  fs::remove(def);
  fs::remove(good);
  fs::remove(bad);
}

TEST_F(ShadecCli, InfoSectionsAndGraph) {
  fs::path good = write_shader("info.glsl", kGood);
  CliRun info = run("info " + good.string());
  ASSERT_EQ(info.status, 0) << info.out;
  for (const char* section : {"nodes: ", "outputs: 1", "fragColor (4 components)", "inputs: 2", "fragCoord.0 fragcoord f32",
                              "iTime.0 uniform f32", "loops: 1", "3 iterations", "candidate trace length: "})
    EXPECT_NE(info.out.find(section), std::string::npos) << "missing '" << section << "' in\n" << info.out;
  CliRun graph = run("info --graph " + good.string());
  ASSERT_EQ(graph.status, 0);
  CompileResult r = compile_file(good.string());
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(graph.out, graph_to_text(*r.program));
  CliRun dot = run("info --dot " + good.string());
  EXPECT_EQ(dot.out, graph_to_dot(*r.program));
  fs::remove(good);
}

TEST_F(ShadecCli, FloatingPointModeOption) {
  fs::path src = write_shader("fp.glsl", "void mainImage(out vec4 fragColor, in vec2 fragCoord) {\n"
                                          "  fragColor = vec4((fragCoord.x + 4.1) + 17.0);\n}\n");
  CliRun strict = run("info --graph " + src.string());
  CliRun mesa = run("info --graph --fp mesa " + src.string());
  EXPECT_EQ(strict.status, 0) << strict.out;
  EXPECT_EQ(mesa.status, 0) << mesa.out;
  EXPECT_EQ(run("info --graph --fp strict " + src.string()).out, strict.out);
  EXPECT_NE(mesa.out, strict.out) << "mesa mode adds the two constants first";
  EXPECT_EQ(run("check --fp mesa " + src.string()).status, 0);
  CliRun bad = run("check --fp fast " + src.string());
  EXPECT_EQ(bad.status, 2) << bad.out;
  EXPECT_NE(bad.out.find("--fp"), std::string::npos) << bad.out;
  fs::remove(src);
}

}  // namespace
}  // namespace st
