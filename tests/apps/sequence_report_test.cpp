// denoise_report --sequences (apps/lib/learn/sequence_report.h): the means over a model's
// sequence metrics, the ratio lines, and the refusal of files that are not such metrics.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "apps/lib/atomic_file.h"
#include "apps/lib/learn/sequence_report.h"
#include "tests/apps/train_fixture.h"

namespace st {
namespace {

namespace fs = std::filesystem;

void write_sequence(const std::string& path, double mse, double pair_mse) {
  const nlohmann::json errors{{"psnr", 30.0}, {"ssim", 0.9}, {"flip", 0.1}, {"mse", mse}};
  const nlohmann::json pair{{"psnr", 40.0}, {"ssim", 0.99}, {"flip", 0.05}, {"mse", pair_mse}};
  nlohmann::json j{{"frames", nlohmann::json::array({{}, {}, {}})},
                   {"last_frame", errors},
                   {"last_pair", pair},
                   {"ours_adjacent_mse", pair_mse},
                   {"reference_adjacent_mse", 0.5}};
  write_file_atomic(path, j.dump());
}

TEST(SequenceReport, AveragesTheSequencesAndPrintsTheRatios) {
  const std::string a = testing_train::fresh_dir("sequences_a"), b = testing_train::fresh_dir("sequences_b");
  fs::create_directories(a);
  fs::create_directories(b);
  write_sequence(a + "/similar0.json", 0.01, 0.002);
  write_sequence(a + "/similar1.json", 0.03, 0.004);
  write_sequence(b + "/similar0.json", 0.04, 0.006);
  const SequenceSummary sa = summarise_sequences({"a", a}), sb = summarise_sequences({"b", b});
  EXPECT_EQ(sa.sequences, 2);
  EXPECT_EQ(sa.frames, 3);
  EXPECT_DOUBLE_EQ(sa.mse, 0.02);
  EXPECT_DOUBLE_EQ(sa.last_pair_mse, 0.003);
  const std::string text = sequence_markdown({sa, sb}, {"a/b"});
  EXPECT_NE(text.find("| a | 2 | 3 |"), std::string::npos) << text;
  EXPECT_NE(text.find("a / b: last frame MSE 50%"), std::string::npos) << text;
  EXPECT_NE(text.find("difference MSE 50%"), std::string::npos) << text;
  EXPECT_THROW(sequence_markdown({sa, sb}, {"a/c"}), std::runtime_error);

  // A metrics file of a single image (no last_frame) or of another length is refused by name.
  write_file_atomic(b + "/closer0.json", R"({"ours": {"psnr": 30}})");
  try {
    summarise_sequences({"b", b});
    ADD_FAILURE() << "a single image's metrics were accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("closer0.json"), std::string::npos) << e.what();
  }
  fs::remove(b + "/closer0.json");
  nlohmann::json longer = nlohmann::json::parse(read_file(a + "/similar0.json"));
  longer["frames"].push_back({});
  write_file_atomic(b + "/farther0.json", longer.dump());
  EXPECT_THROW(summarise_sequences({"b", b}), std::runtime_error);
  const std::string none = testing_train::fresh_dir("sequences_none");
  fs::create_directories(none);
  EXPECT_THROW(summarise_sequences({"empty", none}), std::runtime_error);
  fs::remove_all(none);
  fs::remove_all(a);
  fs::remove_all(b);
}

}  // namespace
}  // namespace st
