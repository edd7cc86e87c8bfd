// shadec simplify end to end on the tiny octave shader: the shader it writes compiles, holds
// what its comment block says and renders with the settings written beside it; a budget it
// cannot reach, a name that would overwrite the original's settings and a shader without
// settings end in one message, their exit status, and no output.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "apps/lib/atomic_file.h"
#include "tests/apps/train_fixture.h"

namespace st {
namespace {

namespace fs = std::filesystem;
using testing_train::fresh_dir;
using testing_train::run;

const std::string kShadec = std::string(SHADETRACE_BINARY_DIR) + "/apps/shadec";
const std::string kOctaves = std::string(SHADETRACE_SOURCE_DIR) + "/tests/apps/data/tiny_octaves.glsl";
const std::string kSmall = " --width 40 --views 1 --fit-views 1 --threads 1 -q";

TEST(ShadecSimplify, WritesAShaderItsSettingsAndThePareto) {
  const fs::path dir = fresh_dir("simplify_ok");
  fs::create_directories(dir);
  const fs::path out = dir / "octaves_cheap.glsl";
  ASSERT_EQ(run(kShadec + " simplify " + kOctaves + " --budget 0.6 -o " + out.string() + " --pareto " +
                (dir / "pareto.tsv").string() + kSmall + " > " + (dir / "stdout.txt").string()),
            0);
  const std::string glsl = read_file(out.string());
  EXPECT_NE(glsl.find("// Simplified from tiny_octaves.glsl by shadec simplify."), std::string::npos);
  EXPECT_NE(glsl.find("//   - "), std::string::npos) << glsl.substr(0, 600);
  const std::string settings = read_file((dir / "octaves_cheap.json").string());
  EXPECT_NE(settings.find("\"shader\": \"octaves_cheap.glsl\""), std::string::npos) << settings;
  // The pareto table: a header, the original, at least one step; a shader per step.
  std::istringstream tsv(read_file((dir / "pareto.tsv").string()));
  std::string line;
  int rows = 0;
  while (std::getline(tsv, line)) ++rows;
  EXPECT_GE(rows, 3);
  EXPECT_TRUE(fs::exists(dir / "pareto.png"));
  EXPECT_TRUE(fs::exists(dir / "pareto_variants" / "step_01.glsl"));
  // It renders with its own settings (cameras from the original's).
  EXPECT_EQ(run(kShadec + " render " + out.string() + " -o " + (dir / "cheap.exr").string() +
                " --no-trace --width 16 --height 12 2> /dev/null"),
            0);
  fs::remove_all(dir);
}

TEST(ShadecSimplify, RefusesCleanly) {
  const fs::path dir = fresh_dir("simplify_bad");
  fs::create_directories(dir);
  const std::string err = (dir / "stderr.txt").string();
  // No edit gets a shader to a thousandth of its cost: nothing is written.
  EXPECT_EQ(run(kShadec + " simplify " + kOctaves + " --budget 0.001 -o " + (dir / "x.glsl").string() + kSmall +
                " 2> " + err),
            1);
  EXPECT_NE(read_file(err).find("no variant within budget"), std::string::npos) << read_file(err);
  EXPECT_FALSE(fs::exists(dir / "x.glsl"));
  EXPECT_FALSE(fs::exists(dir / "x.json"));
  // tiny_octaves_simplified.glsl beside the original would take the original's settings file.
  const std::string beside = std::string(SHADETRACE_SOURCE_DIR) + "/tests/apps/data/tiny_octaves_simplified.glsl";
  EXPECT_EQ(run(kShadec + " simplify " + kOctaves + " -o " + beside + kSmall + " 2> " + err), 2);
  EXPECT_NE(read_file(err).find("the original's"), std::string::npos) << read_file(err);
  EXPECT_FALSE(fs::exists(beside));
  // A shader without settings has no cameras to simplify for.
  std::ofstream(dir / "lonely.glsl") << "void mainImage(out vec4 c, in vec2 f) { c = vec4(sin(f.x)); }\n";
  EXPECT_EQ(run(kShadec + " simplify " + (dir / "lonely.glsl").string() + " -o " + (dir / "y.glsl").string() + kSmall +
                " 2> " + err),
            1);
  EXPECT_NE(read_file(err).find("lonely.json"), std::string::npos) << read_file(err);
  EXPECT_EQ(run(kShadec + " simplify " + kOctaves + " -o " + (dir / "y.exr").string() + kSmall + " 2> " + err), 2);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace st
