// shadec simulate: a simulation program run from the command line (apps/shadec/simulate.cpp).
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "apps/lib/atomic_file.h"
#include "train_fixture.h"

namespace st {
namespace {

using testing_train::fresh_dir;
using testing_train::run;

const std::string kShadec = std::string(SHADETRACE_BINARY_DIR) + "/apps/shadec";
const std::string kBoids = std::string(SHADETRACE_SOURCE_DIR) + "/shaders/boids.glsl";

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// The rows of one step, without the step column.
std::vector<std::string> step_rows(const std::vector<std::string>& csv, int step) {
  std::vector<std::string> rows;
  const std::string prefix = std::to_string(step) + ",";
  for (const std::string& l : csv)
    if (l.rfind(prefix, 0) == 0) rows.push_back(l.substr(prefix.size()));
  return rows;
}

TEST(ShadecSimulate, WritesEveryStepAndResumesFromItsOwnStates) {
  const std::string dir = fresh_dir("simulate");
  std::filesystem::create_directories(dir);
  ASSERT_EQ(run(kShadec + " simulate " + kBoids + " --systems 2 --steps 20 --every 10 --threads 1 -o " + dir +
                "/a.csv --png " + dir + "/a.png --trace-exr " + dir + "/a.exr > /dev/null"),
            0);
  const std::vector<std::string> a = lines(read_file(dir + "/a.csv"));
  ASSERT_EQ(a.size(), 1 + 3 * 80u);  // header, steps 0, 10 and 20 of 2 x 40 boids
  EXPECT_EQ(a[0], "step,system,agent,s0,s1,s2,s3");
  EXPECT_TRUE(std::filesystem::exists(dir + "/a.png"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/a.exr"));
  // Step 10's states written as a start give step 20 after 10 more steps.
  std::string start = "system,agent,s0,s1,s2,s3\n";
  for (const std::string& row : step_rows(a, 10)) start += row + "\n";
  write_file_atomic(dir + "/start.csv", start);
  ASSERT_EQ(run(kShadec + " simulate " + kBoids + " --init " + dir + "/start.csv --steps 10 --every 10 --threads 1 -o " +
                dir + "/b.csv > /dev/null"),
            0);
  EXPECT_EQ(step_rows(lines(read_file(dir + "/b.csv")), 10), step_rows(a, 20));
  std::filesystem::remove_all(dir);
}

TEST(ShadecSimulate, BadStatesAndNonSimulationsAreRefusedAndWriteNothing) {
  const std::string dir = fresh_dir("simulate_bad");
  std::filesystem::create_directories(dir);
  write_file_atomic(dir + "/nan.csv", "0,0,1,2,nan,4\n");
  write_file_atomic(dir + "/missing.csv", "0,0,1,2,3,4\n");  // 39 boids missing
  write_file_atomic(dir + "/shader.glsl", "in vec3 rayDir;\nvoid mainImage(out vec4 c, in vec2 f) { c = vec4(rayDir, 1.0); }\n");
  for (const std::string& args : {kBoids + " --init " + dir + "/nan.csv", kBoids + " --init " + dir + "/missing.csv",
                                   dir + "/shader.glsl"}) {
    EXPECT_EQ(run(kShadec + " simulate " + args + " -o " + dir + "/out.csv 2> " + dir + "/err.txt"), 1) << args;
    EXPECT_FALSE(read_file(dir + "/err.txt").empty());
    EXPECT_FALSE(std::filesystem::exists(dir + "/out.csv"));
  }
  EXPECT_NE(read_file(dir + "/err.txt").find("rayDir"), std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace st
