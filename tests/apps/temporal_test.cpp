// Temporal models (paper Appendix F; apps/lib/learn/temporal.h, temporal_training.h): the
// sequences and the late planes the generator sees, a run that learns and resumes to the
// very weights of an uninterrupted one (generator and temporal discriminator), and infer's
// sequence that starts from the references of its first two frames.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "apps/lib/atomic_file.h"
#include "apps/lib/learn/model_dir.h"
#include "apps/lib/learn/temporal.h"
#include "nn/checkpoint.h"
#include "nn/discriminator.h"
#include "tests/apps/train_fixture.h"

namespace st {
namespace {

namespace fs = std::filesystem;
using namespace testing_train;

DenoiseConfig temporal_config() {
  DenoiseConfig c = tiny_config();
  c.temporal_frames = 5;  // two given, three generated: one chunk for the temporal GAN
  c.lr_schedule = "constant";
  c.warmup_steps = 0;
  c.learning_rate = 1e-3;
  return c;
}

TEST(Temporal, SequencesAreEachTileAtFramesAThirtiethOfASecondApart) {
  TileSet tiles;
  tiles.train.resize(2);
  tiles.train[0].view.time = 1.5f;
  tiles.train[0].x0 = 64;
  tiles.train[1].view.time = 7.0f;
  tiles.train[1].y0 = 32;
  tiles.validation.resize(1);
  const TileSet s = sequence_tiles(tiles, 4);
  ASSERT_EQ(s.train.size(), 8u);
  ASSERT_EQ(s.validation.size(), 4u);
  for (int f = 0; f < 4; ++f) {
    EXPECT_FLOAT_EQ(s.train[size_t(f)].view.time, 1.5f + float(f) / 30);
    EXPECT_EQ(s.train[size_t(f)].x0, 64);
    EXPECT_FLOAT_EQ(s.train[size_t(4 + f)].view.time, 7.0f + float(f) / 30);
    EXPECT_EQ(s.train[size_t(4 + f)].y0, 32);
  }
}

TEST(Temporal, LatePlanesAreEachFramesColourThenOutputExtendedOverTheMargin) {
  const int margin = 2, T = 3, W = T + 2 * margin;
  SeenFrame older, newer;
  for (SeenFrame* f : {&older, &newer}) {
    f->colour = Tensor(1, 3, W, W);
    f->output = Tensor(1, 3, T, T);
  }
  for (size_t i = 0; i < older.colour.size(); ++i) older.colour.data()[i] = float(i), newer.colour.data()[i] = -float(i);
  for (size_t i = 0; i < older.output.size(); ++i) older.output.data()[i] = 0.01f * float(i), newer.output.data()[i] = 0.5f;
  const Tensor late = late_planes(older, newer, margin);
  ASSERT_EQ(late.c(), kTemporalLateChannels);
  ASSERT_EQ(late.h(), W);
  EXPECT_EQ(late.at(0, 1, 4, 5), older.colour.at(0, 1, 4, 5));
  EXPECT_EQ(late.at(0, 7, 4, 5), newer.colour.at(0, 1, 4, 5));
  EXPECT_EQ(late.at(0, 3, margin + 1, margin + 2), older.output.at(0, 0, 1, 2));  // inside the tile
  EXPECT_EQ(late.at(0, 4, 0, 0), older.output.at(0, 1, 0, 0));                    // a corner of the margin
  EXPECT_EQ(late.at(0, 5, W - 1, 3), older.output.at(0, 2, T - 1, 1));             // the bottom margin
  EXPECT_EQ(late.at(0, 11, 1, W - 1), 0.5f);
  newer.output = Tensor(1, 3, T + 1, T);
  EXPECT_THROW(late_planes(older, newer, margin), std::invalid_argument);
}

TEST(Temporal, TheConfigRecordsTheSequenceLengthAndRefusesOneWithoutAGeneratedFrame) {
  DenoiseConfig c = temporal_config();
  EXPECT_EQ(denoise_config_from_json(to_json(c)).temporal_frames, 5);
  nlohmann::json j = to_json(c);
  j["temporal_frames"] = 2;
  EXPECT_THROW(denoise_config_from_json(j), std::invalid_argument);
  j.erase("temporal_frames");  // a run made before temporal models: per-frame
  EXPECT_EQ(denoise_config_from_json(j).temporal_frames, 0);
}

TEST(Temporal, ARunLearnsAndResumesToTheWeightsOfAnUninterruptedOne) {
  const std::string straight = fresh_dir("temporal_straight"), resumed = fresh_dir("temporal_resumed");
  DenoiseConfig config = temporal_config();
  config.tile_size = 40;  // at least the discriminator's receptive field
  config.gan_weight = 0.05;
  config.discriminator_interval = 1;
  config.epochs = 2;
  train_denoiser(config, straight, one_thread());
  const ModelDir s{straight}, r{resumed};
  EXPECT_TRUE(fs::exists(s.temporal_discriminator(2)));
  EXPECT_FALSE(fs::exists(s.temporal_discriminator(1)));  // only the latest is kept
  EXPECT_FALSE(fs::exists(s.discriminator(2)));           // no spatial one for a full shader
  const nlohmann::json stored = nlohmann::json::parse(read_file(s.config()));
  EXPECT_EQ(stored["config"]["temporal_frames"], 5);
  EXPECT_NE(read_checkpoint_info(s.last()).architecture.find(",late=12)"), std::string::npos);

  config.epochs = 1;
  train_denoiser(config, resumed, one_thread());
  config.epochs = 2;
  train_denoiser(config, resumed, one_thread());
  EXPECT_EQ(parameters_of(s.last()), parameters_of(r.last()));
  auto discriminator_weights = [](const std::string& path) {
    PatchGanConfig c;
    c.input_channels = 18;
    PatchGanDiscriminator d(c);
    load_checkpoint(path, d);
    std::vector<float> all;
    for (Parameter* p : d.parameters()) all.insert(all.end(), p->value.data(), p->value.data() + p->value.size());
    return all;
  };
  EXPECT_EQ(discriminator_weights(s.temporal_discriminator(2)), discriminator_weights(r.temporal_discriminator(2)));

  // Without its temporal discriminator the run cannot go on.
  fs::remove(r.temporal_discriminator(2));
  config.epochs = 3;
  EXPECT_THROW(train_denoiser(config, resumed, one_thread()), std::runtime_error);
  fs::remove_all(straight);
  fs::remove_all(resumed);
}

TEST(Temporal, ARunKilledInItsSecondEpochResumesToTheSameWeights) {
  const std::string straight = fresh_dir("temporal_kill_straight"), killed = fresh_dir("temporal_killed");
  const std::string train = kTrain + " --shader " + kShader +
                            " --preset quick --images 2 --tiles 2 --tile-size 40 --spp 4 --batch 1 --epochs 2"
                            " --temporal-frames 5 --gan 0.05 --discriminator-interval 1 --lr-schedule constant"
                            " --warmup 0 --lr 1e-3 --threads 1 2> /dev/null --out ";
  ASSERT_EQ(run(train + straight), 0);
  EXPECT_EQ(run(train + killed + " --stop-after-steps 3"), kStoppedExitCode);  // step 1 of epoch 2
  EXPECT_EQ(read_checkpoint_info(killed + "/last.ckpt").metadata.at("epoch"), "1");
  ASSERT_EQ(run(train + killed), 0);
  EXPECT_EQ(parameters_of(straight + "/last.ckpt"), parameters_of(killed + "/last.ckpt"));
  fs::remove_all(straight);
  fs::remove_all(killed);
}

TEST(Temporal, AFewEpochsLowerTheValidationLoss) {
  const std::string dir = fresh_dir("temporal_learns");
  DenoiseConfig config = temporal_config();
  config.train_tiles = 4;
  config.epochs = 6;
  train_denoiser(config, dir, one_thread());
  std::istringstream log(read_file(ModelDir{dir}.log()));
  std::string line;
  std::vector<double> validation;
  std::getline(log, line);
  while (std::getline(log, line)) validation.push_back(std::stod(line.substr(line.find(',', line.find(',') + 1) + 1)));
  ASSERT_EQ(validation.size(), 6u);
  EXPECT_LT(validation.back(), 0.8 * validation.front());
  fs::remove_all(dir);
}

TEST(Temporal, InferStartsTheSequenceFromTheReferencesOfItsFirstTwoFrames) {
  const std::string model = fresh_dir("temporal_model"), outs = fresh_dir("temporal_out");
  train_denoiser(temporal_config(), model, one_thread());
  fs::create_directories(outs);
  const std::string infer = kInfer + " --model " + model + " --test-set similar --threads 1 --no-supersampling";
  ASSERT_EQ(run(infer + " --frames 4 -o " + outs + "/seq.exr --ref-cache " + outs + "/refs --metrics-json " + outs +
                "/seq.json > " + outs + "/log.txt"),
            0)
      << read_file(outs + "/log.txt");
  const nlohmann::json report = nlohmann::json::parse(read_file(outs + "/seq.json"));
  EXPECT_TRUE(report.at("temporal").get<bool>());
  ASSERT_EQ(report.at("frames").size(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(report["frames"][i]["given"].get<bool>(), i < 2) << i;
  EXPECT_EQ(report["frames"][0]["ours"]["mse"].get<double>(), 0.0);  // a given frame is its reference
  EXPECT_GT(report["frames"][2]["ours"]["mse"].get<double>(), 0.0);
  EXPECT_EQ(report.at("last_frame"), report["frames"][3]["ours"]);
  EXPECT_EQ(report.at("adjacent_pairs_from").get<int>(), 3);
  EXPECT_TRUE(report.contains("last_pair"));
  for (const char* f : {"seq_000", "seq_003"}) EXPECT_TRUE(fs::exists(outs + "/" + f + ".exr")) << f;

  // Without the references to start from, or without a sequence, nothing is done.
  EXPECT_EQ(run(infer + " --frames 4 -o " + outs + "/other.exr > /dev/null 2>&1"), 2);
  EXPECT_EQ(run(infer + " -o " + outs + "/one.exr --ref-cache " + outs + "/refs > /dev/null 2>&1"), 2);
  EXPECT_FALSE(fs::exists(outs + "/other_000.exr"));
  EXPECT_FALSE(fs::exists(outs + "/one.exr"));
  fs::remove_all(model);
  fs::remove_all(outs);
}

}  // namespace
}  // namespace st
