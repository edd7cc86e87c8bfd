// The trace-subsampling study's report (apps/lib/learn/trace_study.h, paper §6.2 and
// Appendix J): the exact sign-flip test, and the tables and tests from run directories.
#include "apps/lib/learn/trace_study.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "apps/lib/atomic_file.h"
#include "tests/apps/train_fixture.h"

namespace st {
namespace {

namespace fs = std::filesystem;

TEST(TraceStudy, SignFlipPValuesAreExact) {
  EXPECT_EQ(sign_flip_p_value({}), 1.0);
  EXPECT_DOUBLE_EQ(sign_flip_p_value({1, 1, 1}), 1.0 / 8);      // only the observed signs reach 3
  EXPECT_DOUBLE_EQ(sign_flip_p_value({1, -1}), 3.0 / 4);        // sums 2, 0, 0, -2 against 0
  EXPECT_DOUBLE_EQ(sign_flip_p_value({-2, -1, -1}), 1.0);       // every assignment is at least -4
  EXPECT_DOUBLE_EQ(sign_flip_p_value({3, 1, -1}), 3.0 / 8);     // sums 5, 3, 3 of 8 reach 3
  std::vector<double> many(24, 0.5);                              // beyond 20: drawn assignments
  EXPECT_LT(sign_flip_p_value(many), 1e-4);
}

// One scored model: four test images of the given ꟻLIP and time (render + whiten + network).
void write_model(const std::string& dir, double flip, double seconds) {
  fs::create_directories(dir + "/tests");
  write_file_atomic(dir + "/config.json", nlohmann::json{{"config", {{"epochs", 1}}}}.dump());
  for (const char* view : {"similar0", "similar1", "closer0", "farther0"}) {
    char csv[400];
    std::snprintf(csv, sizeof csv,
                  "features,view,ours_psnr,ours_ssim,ours_flip,input_psnr,input_ssim,input_flip,ss_psnr,ss_ssim,"
                  "ss_flip,ss_spp,render_s,whiten_s,network_s\n"
                  "trace,%s,30,0.9,%.6f,20,0.5,0.2,nan,nan,nan,nan,%.6f,0,0\n",
                  view, flip, seconds);
    write_file_atomic(dir + "/tests/" + view + ".csv", csv);
  }
}

TEST(TraceStudy, TablesFiguresAndTheOrderingTestFromRuns) {
  const std::string root = testing_train::fresh_dir("trace_study");
  std::vector<TraceStudy> studies;
  for (const std::string shader : {"a", "b"}) {
    TraceStudy s{shader, root + "/full/" + shader, {}};
    write_model(s.full_dir + "/trace-s1", 0.05, 2.0);
    write_model(s.full_dir + "/rgbx-s1", 0.10, 1.0);
    for (int k : {2, 4, 8, 16}) {
      // Oracle better than Uniform better than Opponent at every N; errors grow as N shrinks.
      const double base = 0.05 + 0.005 * k;
      const std::pair<const char*, double> strategies[] = {{"oracle", base}, {"uniform", base * 1.1}, {"opponent", base * 1.3}};
      for (const auto& [strategy, flip] : strategies) {
        const std::string dir = root + "/" + strategy + std::to_string(k) + "/" + shader;
        write_model(dir + "/trace-s1", flip, 1.0 + 1.0 / k);
        s.runs.push_back({strategy, k, dir});
      }
    }
    studies.push_back(s);
  }
  studies[1].runs.push_back({"oracle", 32, root + "/missing/b"});  // listed, not scored
  const std::string md = trace_study_markdown(studies, root + "/figures");
  EXPECT_NE(md.find("| RGBx | – | 0.1000 | 1.000 | 0.500 | 4 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| full trace | 1 | 0.0500 | 0.500 | 1.000 | 4 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| oracle | 1/2 | 0.0600 | 0.600 | 0.750 | 4 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| oracle | 1/32 | – | – | – | 0 |"), std::string::npos) << md;
  // 8 pairs, every ratio 1.1 (and 1.3 / 1.1): p = 2^-8 for both, significant.
  EXPECT_NE(md.find("| oracle beats uniform (uniform / oracle > 1) | 8 | 1.100 | 8/8 | 0.00391 | yes |"), std::string::npos)
      << md;
  EXPECT_NE(md.find("| uniform beats opponent (opponent / uniform > 1) | 8 | 1.182 | 8/8 | 0.00391 | yes |"),
            std::string::npos)
      << md;
  EXPECT_TRUE(fs::exists(root + "/figures/a.png"));
  EXPECT_TRUE(fs::exists(root + "/figures/b.png"));
  fs::remove_all(root);
}

}  // namespace
}  // namespace st
