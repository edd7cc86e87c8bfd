// Golden graph text for each language construct: tests/compiler/golden/<name>.glsl is
// compiled and its graph_to_text compared with <name>.graph. Run with
// SHADETRACE_UPDATE_GOLDEN=1 to rewrite the .graph files after an intended change (and
// review the diff).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "compiler/compile.h"
#include "compiler/graph_text.h"

namespace st {
namespace {

namespace fs = std::filesystem;

fs::path golden_dir() { return fs::path(SHADETRACE_SOURCE_DIR) / "tests" / "compiler" / "golden"; }

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> golden_names() {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(golden_dir()))
    if (e.path().extension() == ".glsl") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

class Golden : public ::testing::TestWithParam<std::string> {};

TEST_P(Golden, GraphTextMatches) {
  fs::path src = golden_dir() / (GetParam() + ".glsl");
  fs::path expected_path = golden_dir() / (GetParam() + ".graph");
  // Compile under a stable file name so the text does not depend on the checkout path.
  CompileResult r = compile_source(read_text(src), GetParam() + ".glsl");
  ASSERT_TRUE(r.ok()) << r.format_diagnostics();
  std::string text = graph_to_text(*r.program);
  const char* update = std::getenv("SHADETRACE_UPDATE_GOLDEN");
  if (update && std::string(update) == "1") {
    fs::path tmp = expected_path;
    tmp += ".tmp";
    std::ofstream(tmp, std::ios::binary) << text;
    fs::rename(tmp, expected_path);
    GTEST_SKIP() << "updated " << expected_path;
  }
  ASSERT_TRUE(fs::exists(expected_path)) << "missing " << expected_path << " (run with SHADETRACE_UPDATE_GOLDEN=1)";
  EXPECT_EQ(text, read_text(expected_path)) << "graph of " << src << " changed";
}

INSTANTIATE_TEST_SUITE_P(Constructs, Golden, ::testing::ValuesIn(golden_names()),
                         [](const ::testing::TestParamInfo<std::string>& info) { return info.param; });

}  // namespace
}  // namespace st
