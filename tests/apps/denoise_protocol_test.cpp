// The denoising protocol's inputs as the released implementation builds them: ours ⊇ RGBx,
// the per-shader trace settings (every_nth, stratified subsampling), the learning-rate
// schedule, the data / training seed split, the presets; and the experiment report.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "apps/lib/atomic_file.h"
#include "apps/lib/learn/denoise_config.h"
#include "apps/lib/learn/denoise_model.h"
#include "apps/lib/learn/denoise_report.h"
#include "apps/lib/learn/evaluation.h"
#include "apps/lib/shader_settings.h"

namespace st {
namespace {

namespace fs = std::filesystem;

const std::string kData = std::string(SHADETRACE_SOURCE_DIR) + "/tests/apps/data";
const std::string kShader = kData + "/tiny_stripes.glsl";
const std::string kSuite = std::string(SHADETRACE_SOURCE_DIR) + "/shaders";

std::string fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("shadetrace_protocol_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

// Every RGBx input of `scene` is also an input of ours: as a trace channel holding the same
// node, or as the same aux plane appended.
void expect_ours_covers_rgbx(const DenoiseScene& scene) {
  const FeatureLayout ours = make_feature_layout(scene.program, FeatureSet::Trace, scene.aux_names, scene.settings.aux);
  const FeatureLayout rgbx = make_feature_layout(scene.program, FeatureSet::Rgbx, scene.aux_names, scene.settings.aux);
  std::vector<NodeId> aux_nodes;
  for (size_t o = 1; o < scene.program.outputs.size(); ++o)
    for (NodeId id : scene.program.outputs[o].components) aux_nodes.push_back(id);
  for (int c = 0; c < rgbx.size(); ++c) {
    const FeatureSource& s = rgbx.channels[size_t(c)];
    const NodeId node = s.kind == FeatureSource::Kind::Colour ? scene.program.outputs[0].components[size_t(s.index)]
                                                              : aux_nodes[size_t(s.index)];
    bool covered = false;
    for (const FeatureSource& t : ours.channels)
      covered |= (t.kind == FeatureSource::Kind::Trace && scene.program.trace[size_t(t.index)] == node) ||
                 (t.kind == s.kind && t.index == s.index);
    EXPECT_TRUE(covered) << scene.shader_path << ": RGBx input " << rgbx.names[size_t(c)] << " is not an input of ours";
  }
}

TEST(DenoiseProtocolTest, OursSeesEveryRgbxFeatureEvenWhenTheTraceIsTiny) {
  for (int target : {200, 3, 1}) {
    const DenoiseScene scene = load_denoise_scene(kShader, {"uniform", target});
    expect_ours_covers_rgbx(scene);
  }
  // With target 1 the outputs alone are kept: colour (4 components) and depth.
  const DenoiseScene tiny = load_denoise_scene(kShader, {"uniform", 1});
  EXPECT_LE(tiny.program.trace.size(), 5u);
  // The ablation switch: one channel, and no aux appended.
  const DenoiseScene ablated = load_denoise_scene(kShader, {"uniform", 1, "program", false});
  EXPECT_EQ(ablated.program.trace.size(), 1u);
  const FeatureLayout layout =
      make_feature_layout(ablated.program, FeatureSet::Trace, ablated.aux_names, ablated.settings.aux, false);
  for (const std::string& name : layout.names) EXPECT_NE(name, "aux.depth");
}

TEST(DenoiseProtocolTest, TheSuiteAtThePresetsKeepsColourAndAux) {
  for (const char* name : {"mandelbrot", "trippy_heart", "venice", "bricks"}) {
    const DenoiseScene scene = load_denoise_scene(kSuite + "/" + name + ".glsl", preset_config("cpu").trace_choice());
    expect_ours_covers_rgbx(scene);
  }
}

TEST(DenoiseProtocolTest, ShaderTraceSettingsApplyEveryNthBeforeTheStride) {
  const std::string dir = fresh_dir("every_nth");
  fs::copy_file(kShader, dir + "/tiny_stripes.glsl");
  nlohmann::json settings = nlohmann::json::parse(read_file(kData + "/tiny_stripes.json"));
  settings["trace"] = {{"every_nth", 2}, {"strategy", "stratified:2"}};
  write_file_atomic(dir + "/tiny_stripes.json", settings.dump());

  const DenoiseScene plain = load_denoise_scene(dir + "/tiny_stripes.glsl", {"full", 200});
  const DenoiseScene released = load_denoise_scene(dir + "/tiny_stripes.glsl", {"shader", 200});
  EXPECT_EQ(plain.trace_every_nth, 1);
  EXPECT_EQ(released.trace_every_nth, 2);
  EXPECT_EQ(released.trace_strategy, "stratified:2");
  // The RGBx width follows the thinned full trace, as the released widths do.
  EXPECT_LT(released.full_trace_length, plain.full_trace_length);
  EXPECT_LT(released.program.trace.size(), released.full_trace_length);
  expect_ours_covers_rgbx(released);

  settings["trace"] = {{"every_nth", 0}};
  write_file_atomic(dir + "/tiny_stripes.json", settings.dump());
  EXPECT_THROW(load_denoise_scene(dir + "/tiny_stripes.glsl", {"shader", 200}), std::runtime_error);
  settings["trace"] = {{"stride", 2}};
  write_file_atomic(dir + "/tiny_stripes.json", settings.dump());
  EXPECT_THROW(load_denoise_scene(dir + "/tiny_stripes.glsl", {"shader", 200}), std::runtime_error);
  fs::remove_all(dir);
}

TEST(DenoiseProtocolTest, LearningRateSchedules) {
  DenoiseConfig c;
  c.learning_rate = 1e-3;
  c.warmup_steps = 10;
  c.lr_schedule = "cosine";
  EXPECT_DOUBLE_EQ(scheduled_learning_rate(c, 0, 110), 1e-4);   // warm-up: (step + 1) / 10
  EXPECT_DOUBLE_EQ(scheduled_learning_rate(c, 9, 110), 1e-3);
  EXPECT_DOUBLE_EQ(scheduled_learning_rate(c, 10, 110), 1e-3);  // cosine from the top
  EXPECT_NEAR(scheduled_learning_rate(c, 60, 110), 5e-4, 1e-12);
  EXPECT_NEAR(scheduled_learning_rate(c, 110, 110), 0.0, 1e-12);
  c.lr_schedule = "step";
  EXPECT_DOUBLE_EQ(scheduled_learning_rate(c, 50, 110), 1e-3);
  EXPECT_DOUBLE_EQ(scheduled_learning_rate(c, 70, 110), 1e-4);
  EXPECT_DOUBLE_EQ(scheduled_learning_rate(c, 100, 110), 1e-5);
  c.lr_schedule = "constant";
  EXPECT_DOUBLE_EQ(scheduled_learning_rate(c, 100, 110), 1e-3);
  c.lr_schedule = "linear";
  EXPECT_THROW(scheduled_learning_rate(c, 100, 110), std::invalid_argument);
}

TEST(DenoiseProtocolTest, TrainingSeedsShareTheDataAndTheTestSet) {
  DenoiseConfig a = preset_config("quick"), b = a;
  a.shader = b.shader = kShader;
  b.seed = 2;
  b.reference_spp = 7;  // references are rendered after the selection: it does not depend on them
  EXPECT_EQ(a.tile_selection_key(), b.tile_selection_key());
  const DenoiseScene scene = load_denoise_scene(kShader);
  const auto va = test_views(scene, a, "similar"), vb = test_views(scene, b, "similar");
  ASSERT_EQ(va.size(), vb.size());
  for (size_t i = 0; i < va.size(); ++i) EXPECT_EQ(va[i].time, vb[i].time);
  b.data_seed = 3;
  EXPECT_NE(a.tile_selection_key(), b.tile_selection_key());
  EXPECT_NE(test_views(scene, b, "similar")[0].time, va[0].time);
  // A stored run from before the split: its one seed was both.
  nlohmann::json old = to_json(a);
  old.erase("data_seed");
  old["seed"] = 5;
  EXPECT_EQ(denoise_config_from_json(old).data_seed, 5u);
}

TEST(DenoiseProtocolTest, PresetsStateEveryNumber) {
  const DenoiseConfig cpu = preset_config("cpu");
  EXPECT_EQ(cpu.tile_size, 128);
  EXPECT_EQ(cpu.train_tiles, 1200);
  EXPECT_EQ(cpu.batch, 6);
  EXPECT_EQ(cpu.trace_strategy, "shader");
  EXPECT_EQ(cpu.test_similar + cpu.test_closer + cpu.test_farther, 30);
  EXPECT_EQ(preset_config("paper").trace_strategy, "shader");
  EXPECT_EQ(preset_config("quick").trace_strategy, "uniform");
  EXPECT_THROW(preset_config("huge"), std::invalid_argument);
  // The JSON round trip keeps every field.
  DenoiseConfig c = cpu;
  c.shader = "x.glsl";
  EXPECT_EQ(to_json(denoise_config_from_json(to_json(c))), to_json(c));
}

const char* kCsvHeader =
    "features,view,ours_psnr,ours_ssim,ours_flip,input_psnr,input_ssim,input_flip,ss_psnr,ss_ssim,ss_flip,ss_spp,"
    "render_s,whiten_s,network_s,ours_mse,input_mse,ss_mse\n";

std::string csv_row(const std::string& features, const std::string& view, double mse, double flip) {
  char row[256];
  std::snprintf(row, sizeof row, "%s,%s,%.6f,0.9,%.4f,20,0.5,0.2,nan,nan,nan,nan,0.1,0.01,0.5,%.9g,0.01,nan\n",
                features.c_str(), view.c_str(), -10 * std::log10(mse), flip, mse);
  return row;
}

// A finished two-epoch model directory scored on similar0, similar1 and farther0.
void write_finished_run(const std::string& dir, const std::string& features, const std::vector<double>& mse,
                        double flip, double best_validation) {
  fs::create_directories(dir + "/tests");
  write_file_atomic(dir + "/config.json", nlohmann::json{{"config", {{"epochs", 2}}}}.dump());
  write_file_atomic(dir + "/log.csv", "epoch,train_loss,validation_loss,seconds,step\n1,0.1," +
                                          std::to_string(2 * best_validation) + ",5,10\n2,0.05," +
                                          std::to_string(best_validation) + ",5,20\n");
  const char* views[3] = {"similar0", "similar1", "farther0"};
  for (size_t i = 0; i < 3; ++i)
    write_file_atomic(dir + "/tests/" + views[i] + ".csv", std::string(kCsvHeader) + csv_row(features, views[i], mse[i], flip));
}

TEST(DenoiseReportTest, ParsesScoresAndComputesRatiosAndWins) {
  const TestScore t = parse_test_csv(std::string(kCsvHeader) + csv_row("trace", "closer3", 0.002, 0.1), "x.csv");
  EXPECT_EQ(t.group, "closer");
  EXPECT_EQ(t.index, 3);
  EXPECT_DOUBLE_EQ(t.mse, 0.002);
  EXPECT_TRUE(std::isnan(t.ss_psnr));
  // A CSV from before the MSE column: recovered from the PSNR.
  const TestScore old = parse_test_csv(
      "features,view,ours_psnr,ours_ssim,ours_flip,input_psnr,input_ssim,input_flip,ss_psnr,ss_ssim,ss_flip,ss_spp\n"
      "rgbx,similar0,30,0.9,0.1,20,0.5,0.2,31,0.9,0.05,40\n",
      "old.csv");
  EXPECT_NEAR(old.mse, 1e-3, 1e-12);
  EXPECT_THROW(parse_test_csv("features,view\nrgbx,elsewhere1\n", "bad.csv"), std::runtime_error);
  EXPECT_THROW(parse_test_csv(std::string(kCsvHeader), "short.csv"), std::runtime_error);

  // Two models on the same three images: ours halves the MSE on two, loses on one.
  const std::string runs = fresh_dir("report");
  write_finished_run(runs + "/tiny/trace-s1", "trace", {0.001, 0.001, 0.004}, 0.08, 0.1);
  write_finished_run(runs + "/tiny/rgbx-s1", "rgbx", {0.002, 0.002, 0.002}, 0.1, 0.1);
  const std::vector<ModelRun> read = read_shader_runs(runs + "/tiny");
  ASSERT_EQ(read.size(), 2u);
  EXPECT_TRUE(read[0].finished());
  const std::string md = results_markdown({{"tiny", read}}, "test");
  EXPECT_NE(md.find("| 100% | 80% | 2/3 |"), std::string::npos) << md;  // (1+1+4)/(2+2+2), 0.08/0.1
  EXPECT_NE(md.find("| tiny | 1 | farther | 1 |"), std::string::npos) << md;
  EXPECT_NE(md.find("Mean ꟻLIP ours/RGBx over 1 shader(s) (seeds averaged first): **80%** (the paper's Table 1, "
                    "denoising rows, LPIPS: 66%)"),
            std::string::npos)
      << md;
  // One network for several shaders compares with the paper's rows of that (§6.3).
  EXPECT_NE(results_markdown({{"tiny", read}}, "test", false, true).find("\"Shared\" rows, LPIPS: 58%"), std::string::npos);
  save_learning_curves(read, runs + "/curves.png");
  EXPECT_TRUE(fs::exists(runs + "/curves.png"));
  fs::remove_all(runs);
}

// MSE of 8-bit images apart where the rays hit and miss; a part without pixels is NaN.
TEST(DenoiseReportTest, HitSplitErrorsAverageEachKindOfPixelApart) {
  // 2x2 planar RGB: pixels 0 and 1 hit, 2 and 3 miss. Errors of 51/255 = 0.2 in every
  // channel of pixel 0 and of 102/255 = 0.4 in channel 1 of pixel 3.
  const std::vector<float> reference(12, 0.0f);
  std::vector<float> test(12, 0.0f);
  for (int c = 0; c < 3; ++c) test[size_t(c) * 4 + 0] = 0.2f;
  test[1 * 4 + 3] = 0.4f;
  const HitSplitErrors e = hit_split_errors(reference, test, {1, 1, 0, 0}, 2, 2);
  EXPECT_DOUBLE_EQ(e.hit_fraction, 0.5);
  EXPECT_NEAR(e.mse_hit, 3 * 0.04 / 6, 1e-7);
  EXPECT_NEAR(e.mse_miss, 0.16 / 6, 1e-7);
  // Their pixel-weighted mean is the whole image's MSE.
  EXPECT_NEAR(0.5 * e.mse_hit + 0.5 * e.mse_miss, (3 * 0.04 + 0.16) / 12, 1e-7);
  EXPECT_TRUE(std::isnan(hit_split_errors(reference, test, {1, 1, 1, 1}, 2, 2).mse_miss));
  EXPECT_THROW(hit_split_errors(reference, test, {1, 1, 0}, 2, 2), std::invalid_argument);
}

TEST(DenoiseReportTest, InputsOutsideTheirTrainingRangeAreCountedByKind) {
  // One image of 2 pixels: two trace channels, a jitter plane, R, an aux plane, a condition.
  FeatureLayout layout;
  using K = FeatureSource::Kind;
  layout.channels = {{K::Trace, 0}, {K::Trace, 1}, {K::Jitter, 0}, {K::Colour, 0}, {K::Aux, 0}, {K::Aux, 1}};
  layout.condition_inputs = {5};
  const std::vector<std::vector<float>> planes = {
      {1.0f, -1.5f},   // trace: the range's ends are inside, past it is outside
      {2.0f, -2.0f},   // trace: clamped values are outside
      {1.7f, -1.7f},   // jitter: not counted
      {-1.0f, 0.3f},   // colour
      {1.25f, 0.0f},   // aux
      {9.0f, 9.0f}};   // a task's condition: not whitened, not counted
  Tensor input = Tensor::uninitialized(1, int(planes.size()), 1, 2);
  for (size_t c = 0; c < planes.size(); ++c) std::copy(planes[c].begin(), planes[c].end(), input.plane(0, int(c)));
  InputsOutsideRange counts;
  count_inputs_outside_range(input, layout, counts);
  EXPECT_EQ(counts.trace, 3u);
  EXPECT_EQ(counts.trace_values, 4u);
  EXPECT_EQ(counts.features, 1u);
  EXPECT_EQ(counts.feature_values, 4u);
  EXPECT_DOUBLE_EQ(counts.trace_fraction(), 0.75);
  count_inputs_outside_range(input, layout, counts);  // counts accumulate (band by band)
  EXPECT_DOUBLE_EQ(counts.feature_fraction(), 0.25);
  EXPECT_DOUBLE_EQ(counts.fraction(), 0.5);
  EXPECT_TRUE(std::isnan(InputsOutsideRange{}.trace_fraction()));
}

// Scores with the hit / miss columns give the split table; a model scored before its last
// epoch is tabulated only when asked, and labelled with the epochs it ran.
TEST(DenoiseReportTest, SplitTableAndUnfinishedModels) {
  const std::string runs = fresh_dir("split");
  const std::string header = std::string(kCsvHeader, std::strlen(kCsvHeader) - 1) + ",hit_fraction,ours_mse_hit,ours_mse_miss\n";
  for (const char* features : {"trace", "rgbx"}) {
    const std::string dir = runs + "/tiny/" + features + "-s1";
    const bool ours = std::string(features) == "trace";
    write_finished_run(dir, features, {0.002, 0.002, 0.002}, 0.1, 0.1);
    for (const char* view : {"similar0", "similar1", "farther0"}) {
      std::string row = csv_row(features, view, 0.002, 0.1);
      row.pop_back();
      row += ours ? ",0.75,0.001,0.005\n" : ",0.75,0.002,0.002\n";
      write_file_atomic(dir + "/tests/" + view + ".csv", header + row);
    }
  }
  const std::string md = results_markdown({{"tiny", read_shader_runs(runs + "/tiny")}}, "test");
  EXPECT_NE(md.find("| tiny | 1 | 25% | 0.002000, 0.001000 (50%) | 0.002000, 0.005000 |"), std::string::npos) << md;
  // A scene that fills the frame has no error where rays miss: said, not printed as nan.
  for (const char* features : {"trace", "rgbx"}) {
    const std::string dir = runs + "/filled/" + features + "-s1";
    write_finished_run(dir, features, {0.002, 0.002, 0.002}, 0.1, 0.1);
    std::string row = csv_row(features, "similar0", 0.002, 0.1);
    row.pop_back();
    write_file_atomic(dir + "/tests/similar0.csv", header + row + ",1,0.002,nan\n");
  }
  const std::string filled = results_markdown({{"filled", read_shader_runs(runs + "/filled")}}, "test");
  EXPECT_NE(filled.find("| filled | 1 | 0% | 0.002000, 0.002000 (100%) | no such pixels |"), std::string::npos) << filled;

  // RGBx stopped after epoch 1 of 2 but scored: hidden by default, labelled when included.
  write_file_atomic(runs + "/tiny/rgbx-s1/log.csv", "epoch,train_loss,validation_loss,seconds,step\n1,0.1,0.2,5,10\n");
  const std::vector<ModelRun> read = read_shader_runs(runs + "/tiny");
  EXPECT_NE(results_markdown({{"tiny", read}}, "test").find("training (1/2 epochs)"), std::string::npos);
  const std::string with = results_markdown({{"tiny", read}}, "test", true);
  EXPECT_NE(with.find("| tiny (RGBx at epoch 1/2) | 1 | 3 |"), std::string::npos) << with;
  fs::remove_all(runs);
}

// The ablation table: a variant that trained only ours borrows the base's RGBx of the same
// seed; ratios are per seed, then averaged.
TEST(DenoiseReportTest, AblationTableComparesEachVariantWithTheBase) {
  const std::string runs = fresh_dir("ablation");
  for (int seed : {1, 2}) {
    const std::string s = "-s" + std::to_string(seed);
    write_finished_run(runs + "/base/tiny/trace" + s, "trace", {0.001, 0.001, 0.001}, 0.08, 0.05);
    write_finished_run(runs + "/base/tiny/rgbx" + s, "rgbx", {0.002, 0.002, 0.002}, 0.1, 0.1);
    // Without the item ours only matches RGBx in seed 1 and is 1.5x it in seed 2.
    write_finished_run(runs + "/off/tiny/trace" + s, "trace", std::vector<double>(3, seed == 1 ? 0.002 : 0.003),
                       seed == 1 ? 0.1 : 0.15, 0.1);
  }
  const std::string md = ablation_markdown(runs + "/base/tiny", {{"the item", runs + "/off/tiny"}});
  EXPECT_NE(md.find("| the item | 1 | 100% → 50% | 100% → 80% | 100% → 50% |"), std::string::npos) << md;
  EXPECT_NE(md.find("| the item | 2 | 150% → 50% | 150% → 80% | 100% → 50% |"), std::string::npos) << md;
  EXPECT_NE(md.find("| the item | mean | 125% → 50% | 125% → 80% | 100% → 50% |"), std::string::npos) << md;
  // A variant with no finished model says so instead of inventing a ratio.
  fs::create_directories(runs + "/empty/tiny");
  const std::string none = ablation_markdown(runs + "/base/tiny", {{"nothing", runs + "/empty/tiny"}});
  EXPECT_NE(none.find("| nothing | 1 | – → 50% | – → 80% | – → 50% |"), std::string::npos) << none;
  EXPECT_NE(none.find("| nothing | mean | – → 50% | – → 80% | – → 50% |"), std::string::npos) << none;
  fs::remove_all(runs);
}

}  // namespace
}  // namespace st
