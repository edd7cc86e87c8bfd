// train's trace options end up in config.json, and a model is refused by infer and by a
// resumed train when what it records of its trace no longer matches what the compiler
// produces (paper Appendix G for the emulation option).
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "apps/lib/atomic_file.h"
#include "apps/lib/learn/evaluation.h"
#include "apps/lib/learn/training.h"
#include "tests/apps/train_fixture.h"

namespace st {
namespace {

namespace fs = std::filesystem;
using namespace testing_train;


std::string capture(const std::string& command, int* status) {
  const std::string out = fresh_dir("stdout") + ".txt";
  const int s = std::system((command + " > " + out + " 2>&1").c_str());
  *status = WIFEXITED(s) ? WEXITSTATUS(s) : -1;
  std::string text = fs::exists(out) ? read_file(out) : "";
  fs::remove(out);
  return text;
}

TEST(TraceOptionsTest, TrainCommandLineParsesStrategyLengthAndEmulation) {
  ASSERT_TRUE(fs::exists(kTrain)) << kTrain << " not built";
  int status = 0;
  const std::string base = kTrain + " --show-config --shader " + kShader;
  nlohmann::json shown = nlohmann::json::parse(capture(base + " --trace stratified:2:40 --emulate-branches", &status));
  ASSERT_EQ(status, 0);
  EXPECT_EQ(shown["trace_strategy"], "stratified:2");
  EXPECT_EQ(shown["trace_target"], 40);
  EXPECT_EQ(shown["emulate_branches"], true);
  shown = nlohmann::json::parse(capture(base + " --trace uniform:30 --trace-length 50", &status));
  EXPECT_EQ(shown["trace_strategy"], "uniform");
  EXPECT_EQ(shown["trace_target"], 50);  // an explicit --trace-length wins
  EXPECT_EQ(shown["emulate_branches"], false);
  shown = nlohmann::json::parse(capture(base + " --trace shader", &status));
  EXPECT_EQ(shown["trace_strategy"], "shader");
  const std::string refused = capture(base + " --trace uniform:x", &status);
  EXPECT_EQ(status, 2);
  EXPECT_NE(refused.find("--trace"), std::string::npos) << refused;
}

TEST(TraceOptionsTest, EmulationIsRecordedAndEntersTheTraceHash) {
  const std::string plain = fresh_dir("plain"), emulated = fresh_dir("emulated");
  DenoiseConfig config = tiny_config();
  train_denoiser(config, plain, one_thread());
  config.emulate_branches = true;
  train_denoiser(config, emulated, one_thread());
  const nlohmann::json a = nlohmann::json::parse(read_file(plain + "/config.json"));
  const nlohmann::json b = nlohmann::json::parse(read_file(emulated + "/config.json"));
  EXPECT_EQ(a["config"]["emulate_branches"], false);
  EXPECT_EQ(b["config"]["emulate_branches"], true);
  EXPECT_EQ(b["trace"]["emulate_branches"], true);
  EXPECT_NE(a["trace_hash"], b["trace_hash"]);
  EXPECT_EQ(b["trace"]["channels"], a["trace"]["channels"]);  // emulation wraps channels, it keeps their number
  EXPECT_NO_THROW(LoadedDenoiser(emulated, "", 1));
  // The other emulation on the same directory is another run.
  config.emulate_branches = false;
  EXPECT_THROW(train_denoiser(config, emulated, one_thread()), std::runtime_error);
  for (const auto& d : {plain, emulated}) fs::remove_all(d);
}

// As if the compiler had changed since training: each trace option and count in the record,
// and the hash, refused with a message that names it.
TEST(TraceOptionsTest, AModelWhoseTraceNoLongerMatchesIsRefused) {
  const std::string dir = fresh_dir("mismatch");
  DenoiseConfig config = tiny_config();
  train_denoiser(config, dir, one_thread());
  const std::string original = read_file(dir + "/config.json");
  const nlohmann::json stored = nlohmann::json::parse(original);
  ASSERT_TRUE(stored.contains("trace"));
  for (const auto& [key, value] : stored["trace"].items()) {
    SCOPED_TRACE(key);
    nlohmann::json edited = stored;
    edited["trace"][key] = value.is_boolean() ? nlohmann::json(!value.get<bool>())
                           : value.is_string() ? nlohmann::json(value.get<std::string>() + "x")
                                               : nlohmann::json(value.get<long>() + 1);
    write_file_atomic(dir + "/config.json", edited.dump());
    try {
      LoadedDenoiser loaded(dir, "", 1);
      ADD_FAILURE() << "expected infer to refuse";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("trace with " + key), std::string::npos) << e.what();
    }
  }
  nlohmann::json edited = stored;
  edited["trace_hash"] = "0123456789abcdef";
  write_file_atomic(dir + "/config.json", edited.dump());
  try {
    LoadedDenoiser loaded(dir, "", 1);
    ADD_FAILURE() << "expected infer to refuse";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("trace hash"), std::string::npos) << e.what();
  }
  // A resumed train refuses too (the run has one more epoch to go).
  config.epochs = 2;
  try {
    train_denoiser(config, dir, one_thread());
    ADD_FAILURE() << "expected the resumed train to refuse";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("trace hash"), std::string::npos) << e.what();
  }
  write_file_atomic(dir + "/config.json", original);
  EXPECT_NO_THROW(LoadedDenoiser(dir, "", 1));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace st
