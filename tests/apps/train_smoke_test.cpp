// End to end on a tiny shader: train (two tiny tiles, two steps) -> checkpoint -> infer ->
// metrics; and the kill-and-resume contract of the train binary.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "apps/lib/atomic_file.h"
#include "apps/lib/learn/evaluation.h"
#include "apps/lib/learn/reference_cache.h"
#include "apps/lib/learn/training.h"
#include "nn/checkpoint.h"
#include "nn/model.h"
#include "runtime/exr_io.h"
#include "tests/apps/train_fixture.h"

namespace st {
namespace {

namespace fs = std::filesystem;
using namespace testing_train;


int count_csv_rows(const std::string& path) {
  std::istringstream in(read_file(path));
  std::string line;
  int rows = -1;  // header
  while (std::getline(in, line))
    if (!line.empty()) ++rows;
  return rows;
}

bool has_temporary_files(const std::string& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename().string().find(".tmp") != std::string::npos) return true;
  return false;
}

TEST(TrainSmokeTest, TrainCheckpointInferMetrics) {
  const std::string dir = fresh_dir("smoke");
  DenoiseConfig config = tiny_config(FeatureSet::Trace);  // two tiles, batch 1: two steps
  train_denoiser(config, dir, one_thread());
  for (const char* f : {"config.json", "tiles.json", "whitening.txt", "last.ckpt", "best.ckpt", "log.csv", "loss.png"})
    EXPECT_TRUE(fs::exists(dir + "/" + f)) << f;
  EXPECT_EQ(count_csv_rows(dir + "/log.csv"), 1);
  EXPECT_EQ(read_checkpoint_info(dir + "/last.ckpt").optimizer_step, 2);

  const LoadedDenoiser denoiser(dir, "", 1);
  const auto views = test_views(denoiser.scene(), denoiser.config(), "similar");
  ASSERT_EQ(views.size(), 1u);
  const auto result = denoiser.denoise(views[0], 5);
  const int W = denoiser.scene().settings.image_width, H = denoiser.scene().settings.image_height;
  ASSERT_EQ(result.output.size(), size_t(3) * W * H);
  for (float v : result.output) ASSERT_TRUE(v >= 0.0f && v <= 1.0f);
  const Frame reference = ReferenceCache::render(
      {denoiser.scene().scene_hash, views[0].camera, views[0].time, W, H, 0, 0, W, H, 16, 0.5f, 9},
      *denoiser.scene().renderer, 1);
  const ImageErrors ours = image_errors(reference.color, result.output, W, H);
  EXPECT_TRUE(std::isfinite(ours.psnr) && ours.psnr > 0);
  EXPECT_GT(ours.flip, 0.0);
  EXPECT_LT(ours.flip, 1.0);
  // An RGBx model of the same shader gets the width that matches the trace model's weights.
  const auto rgbx = model_shape(denoiser.scene(), tiny_config(FeatureSet::Rgbx));
  EXPECT_EQ(rgbx.layout.size(), 4);  // R, G, B, depth
  EXPECT_EQ(rgbx.net.first_width,
            width_for_baseline(int(denoiser.scene().full_trace_length) + 2, rgbx.layout.size()));
  fs::remove_all(dir);
}

TEST(TrainSmokeTest, ADifferentRunInTheSameDirectoryIsRefused) {
  const std::string dir = fresh_dir("refuse");
  DenoiseConfig config = tiny_config(FeatureSet::Rgb);
  train_denoiser(config, dir, one_thread());
  config.tile_size = 10;
  EXPECT_THROW(train_denoiser(config, dir, one_thread()), std::runtime_error);
  fs::remove_all(dir);
}

// A finished run committed without its last.ckpt is finished (its log says so): training
// it again changes nothing. Without last.ckpt an unfinished run cannot go on: refused.
TEST(TrainSmokeTest, AFinishedRunWithoutLastCheckpointIsNotTrainedAgain) {
  const std::string dir = fresh_dir("no_last");
  DenoiseConfig config = tiny_config(FeatureSet::Rgb);
  train_denoiser(config, dir, one_thread());
  fs::remove(dir + "/last.ckpt");
  const std::string best = read_file(dir + "/best.ckpt"), history = read_file(dir + "/log.csv");
  train_denoiser(config, dir, one_thread());
  EXPECT_FALSE(fs::exists(dir + "/last.ckpt"));
  EXPECT_EQ(read_file(dir + "/best.ckpt"), best);
  EXPECT_EQ(read_file(dir + "/log.csv"), history);
  config.epochs = 2;
  EXPECT_THROW(train_denoiser(config, dir, one_thread()), std::runtime_error);
  EXPECT_EQ(read_file(dir + "/best.ckpt"), best);
  fs::remove_all(dir);
}

// A run that failed before training anything (here: tiles larger than the image) does not
// hold the directory: the corrected rerun replaces its arguments and trains (issue 21).
TEST(TrainSmokeTest, AFailedRunDoesNotBlockItsCorrectedRerun) {
  const std::string dir = fresh_dir("failed_first");
  DenoiseConfig bad = tiny_config(FeatureSet::Rgb);
  bad.tile_size = 100000;
  EXPECT_THROW(train_denoiser(bad, dir, one_thread()), std::exception);
  const DenoiseConfig good = tiny_config(FeatureSet::Rgb);
  EXPECT_NO_THROW(train_denoiser(good, dir, one_thread()));
  EXPECT_TRUE(fs::exists(dir + "/best.ckpt"));
  // Once it has trained, other arguments are another run again.
  EXPECT_THROW(train_denoiser(bad, dir, one_thread()), std::runtime_error);
  fs::remove_all(dir);
}

// A checkpoint of another model with the same architecture (here: the model's own weights
// relabelled as another shader's) is refused by infer and by a resumed train (issue 21).
TEST(TrainSmokeTest, ACheckpointOfAnotherModelIsRefused) {
  const std::string dir = fresh_dir("foreign_ckpt");
  DenoiseConfig config = tiny_config(FeatureSet::Rgb);
  train_denoiser(config, dir, one_thread());
  ASSERT_NO_THROW(LoadedDenoiser(dir, "", 1));
  const CheckpointInfo info = read_checkpoint_info(dir + "/best.ckpt");
  DenoiseNet net(parse_denoise_net_description(info.architecture));
  load_checkpoint(dir + "/best.ckpt", net);
  CheckpointMetadata foreign = info.metadata;
  foreign["scene_hash"] = "0123456789abcdef";
  save_checkpoint(dir + "/best.ckpt", net, nullptr, foreign);
  try {
    LoadedDenoiser loaded(dir, "", 1);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("a checkpoint of another model"), std::string::npos) << e.what();
  }
  save_checkpoint(dir + "/last.ckpt", net, nullptr, foreign);
  config.epochs = 2;
  EXPECT_THROW(train_denoiser(config, dir, one_thread()), std::runtime_error);
  fs::remove_all(dir);
}

// Damaged model files fail with the file's name and what is wrong, not deep in a layer.
TEST(TrainSmokeTest, DamagedConfigAndTileListNameTheFile) {
  const std::string dir = fresh_dir("damaged");
  const DenoiseConfig config = tiny_config(FeatureSet::Rgb);
  train_denoiser(config, dir, one_thread());
  const std::string original = read_file(dir + "/config.json");
  nlohmann::json edited = nlohmann::json::parse(original);
  edited["config"]["margin"] = -16;
  write_file_atomic(dir + "/config.json", edited.dump());
  try {
    LoadedDenoiser loaded(dir, "", 1);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("config.json"), std::string::npos) << what;
    EXPECT_NE(what.find("margin"), std::string::npos) << what;
  }
  write_file_atomic(dir + "/config.json", original);
  const std::string tiles = read_file(dir + "/tiles.json");
  write_file_atomic(dir + "/tiles.json", tiles.substr(0, tiles.size() / 2));
  fs::remove(dir + "/last.ckpt");
  fs::remove(dir + "/best.ckpt");
  try {
    train_denoiser(config, dir, one_thread());
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("tiles.json: not a valid tile list"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

// infer validates everything before the work and writes its files last: a refused or
// failed run leaves no output behind (issue 21).
// The exit status says what kind of failure it was (apps/lib/cli.h): usage 2, a shader that
// does not compile 3, a run that failed 1.
TEST(TrainSmokeTest, ExitStatusByKindOfFailure) {
  const std::string dir = fresh_dir("exit_status");
  fs::create_directories(dir);
  const std::string source = std::string(SHADETRACE_SOURCE_DIR) + "/shaders/mandelbrot";
  fs::copy_file(source + ".json", dir + "/mandelbrot.json");
  std::ofstream(dir + "/mandelbrot.glsl") << read_file(source + ".glsl") << "\nfloat broken(\n";
  const std::string train = std::string(SHADETRACE_BINARY_DIR) + "/apps/train --preset quick --threads 1 --shader ";
  EXPECT_EQ(run(train + source + ".glsl 2> /dev/null"), 2);  // no --out
  EXPECT_EQ(run(train + source + ".glsl --out " + dir + "/a --lr nan 2> /dev/null"), 2);
  EXPECT_EQ(run(train + source + ".glsl --out " + dir + "/b --no-such-flag 2> /dev/null"), 2);
  EXPECT_EQ(run(train + dir + "/mandelbrot.glsl --out " + dir + "/c > /dev/null 2>&1"), 3);
  EXPECT_EQ(run(train + source + ".glsl --out " + dir + "/d --tile-size 100000 > /dev/null 2>&1"), 1);
  fs::remove_all(dir);
}

TEST(InferTest, RefusedRunsLeaveNoOutput) {
  const std::string dir = fresh_dir("infer_refusals"), outs = dir + "_out";
  train_denoiser(tiny_config(FeatureSet::Rgb), dir, one_thread());
  fs::create_directories(outs);
  Frame small;
  small.width = small.height = 2;
  small.color.assign(12, 0.5f);
  write_exr(outs + "/small_ref.exr", small, {}, false);
  const std::string infer = std::string(SHADETRACE_BINARY_DIR) + "/apps/infer --model " + dir +
                            " --test-set similar --threads 1 --no-supersampling -o " + outs + "/d.exr";
  // With the exit status of each kind (apps/lib/cli.h): 2 usage, 1 the work failed.
  const std::pair<std::string, int> refusals[] = {
      {" --side-by-side " + outs + "/s.png", 2},
      {" --metrics-csv " + outs + "/m.csv", 2},
      {" --png " + outs + "/d.exr", 2},
      {" --ref " + outs + "/small_ref.exr", 1},
      {" --ref " + outs + "/small_ref.exr --baseline " + outs + "/small_ref.exr --side-by-side " + outs + "/s.png", 1},
      {" --metrics-json " + outs + "/no_dir/m.json", 1},
      {" --png " + dir + "/loss.png", 2}};
  for (const auto& [extra, status] : refusals) {
    SCOPED_TRACE(extra);
    EXPECT_EQ(run(infer + extra + " > /dev/null 2>&1"), status);
    EXPECT_FALSE(fs::exists(outs + "/d.exr"));
    EXPECT_FALSE(fs::exists(outs + "/s.png"));
  }
  EXPECT_EQ(run(infer + " > /dev/null 2>&1"), 0);
  EXPECT_TRUE(fs::exists(outs + "/d.exr"));
  fs::remove_all(dir);
  fs::remove_all(outs);
}

TEST(TrainResumeTest, KilledMidEpochResumesAndMatchesAnUninterruptedRun) {
  ASSERT_TRUE(fs::exists(kTrain)) << kTrain << " not built";
  const std::string killed = fresh_dir("killed"), straight = fresh_dir("straight"), cache = fresh_dir("cache");
  const std::string args = " --shader " + kShader +
                           " --features trace --images 2 --tiles 4 --tile-size 8 --batch 2 --spp 4 --epochs 2"
                           " --threads 1 --cache " + cache + " 2>/dev/null";
  ASSERT_EQ(run(kTrain + " --out " + straight + args), 0);
  // Two steps per epoch: the third step is the first of epoch 2.
  ASSERT_EQ(run(kTrain + " --out " + killed + args + " --stop-after-steps 3"), kStoppedExitCode);
  EXPECT_FALSE(has_temporary_files(killed));
  EXPECT_EQ(count_csv_rows(killed + "/log.csv"), 1);
  EXPECT_EQ(read_checkpoint_info(killed + "/last.ckpt").metadata.at("epoch"), "1");
  ASSERT_EQ(run(kTrain + " --out " + killed + args), 0);
  EXPECT_EQ(count_csv_rows(killed + "/log.csv"), 2);
  EXPECT_EQ(read_checkpoint_info(killed + "/last.ckpt").optimizer_step, 4);
  EXPECT_EQ(parameters_of(killed + "/last.ckpt"), parameters_of(straight + "/last.ckpt"));
  EXPECT_FALSE(has_temporary_files(killed));
  // Other arguments on the same directory: one clear error, non-zero exit.
  EXPECT_EQ(run(kTrain + " --out " + killed + args + " --lr 0.5"), 1);
  for (const auto& d : {killed, straight, cache}) fs::remove_all(d);
}

}  // namespace
}  // namespace st
