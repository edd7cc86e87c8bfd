// train --task blur | sharpen (paper §5.3, apps/lib/learn/task.h): the targets are the
// references post-processed tile by tile, blur gives the network its blur-size map as one
// more channel that whitening passes through, and infer scores against the post-processed
// test reference.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "apps/lib/atomic_file.h"
#include "apps/lib/image/defocus_blur.h"
#include "apps/lib/image/local_laplacian.h"
#include "apps/lib/image/metrics.h"
#include "apps/lib/learn/dataset.h"
#include "apps/lib/learn/denoise_model.h"
#include "apps/lib/learn/evaluation.h"
#include "apps/lib/learn/task.h"
#include "tests/apps/train_fixture.h"

namespace st {
namespace {

namespace fs = std::filesystem;
using namespace testing_train;

const std::string kData = std::string(SHADETRACE_SOURCE_DIR) + "/tests/apps/data";

TEST(TaskPostProcess, TheTasksAndTheirParts) {
  EXPECT_EQ(task_named("blur").target, Task::Target::DefocusBlur);
  EXPECT_EQ(task_named("blur").conditions, std::vector<std::string>{"blur_size"});
  EXPECT_EQ(task_named("sharpen").target, Task::Target::Sharpen);
  EXPECT_FALSE(task_named("sharpen").input_from_simplified);
  EXPECT_TRUE(task_named("simplified_sharpen").input_from_simplified);
  EXPECT_EQ(task_named("denoise").target, Task::Target::Reference);
  try {
    task_named("deblur");
    ADD_FAILURE() << "an unknown task was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("blur, sharpen"), std::string::npos) << e.what();
  }
  // The paper's 7 levels where the sides allow them; fewer for small tiles.
  EXPECT_EQ(sharpen_pyramid_levels(960, 640), 7);
  EXPECT_EQ(sharpen_pyramid_levels(128, 128), 7);
  EXPECT_EQ(sharpen_pyramid_levels(64, 48), 5);
  EXPECT_EQ(sharpen_pyramid_levels(8, 8), 4);
  EXPECT_EQ(sharpen_pyramid_levels(7, 5), 1);
}

// The dataset of a tiny run of `task`, references prepared.
struct TinyData {
  DenoiseConfig config;
  DenoiseScene scene;
  std::string cache;
  std::unique_ptr<DenoiseDataset> data;
  TinyData(const std::string& task, const std::string& name) : config(tiny_config()), cache(fresh_dir(name)) {
    config.task = task;
    scene = load_task_scene(config.shader, task, config.trace_choice());
    const TileSet tiles = select_dataset_tiles(scene, config, 1, nullptr);
    data = std::make_unique<DenoiseDataset>(scene, config, tiles, cache, 1);
    data->prepare_references(nullptr);
  }
  ~TinyData() { fs::remove_all(cache); }
};

TEST(TaskPostProcess, SharpenTargetsAreTheReferencesSharpenedTileByTile) {
  TinyData denoise("denoise", "task_sharpen_plain"), sharpen("sharpen", "task_sharpen");
  const int T = sharpen.config.tile_size;
  LocalLaplacianOptions options;
  options.pyramid_levels = sharpen_pyramid_levels(T, T);
  for (size_t i = 0; i < sharpen.data->tiles().train.size(); ++i) {
    const std::vector<float>& reference = denoise.data->reference(false, i);
    const std::vector<float> ground_truth = quantize_8bit(reference);
    EXPECT_EQ(sharpen.data->reference(false, i), local_laplacian({ground_truth, T, T}, options)) << "tile " << i;
    EXPECT_NE(sharpen.data->reference(false, i), reference);
  }
  // No extra input planes: the frame is the shader's.
  Frame frame;
  sharpen.data->render_input(false, 0, 7, true, frame);
  EXPECT_EQ(frame.aux_names, sharpen.scene.aux_names);
}

TEST(TaskPostProcess, BlurAddsItsBlurSizeChannelAndBlursByIt) {
  TinyData blur("blur", "task_blur");
  const int T = blur.config.tile_size, m = blur.config.margin;
  Frame frame;
  blur.data->render_input(false, 0, 7, true, frame);
  ASSERT_EQ(frame.aux_names.back(), "blur_size");
  ASSERT_EQ(frame.aux_names.size(), blur.scene.aux_names.size() + 1);
  const size_t plane = size_t(frame.width) * frame.height;
  ASSERT_EQ(frame.aux.size(), frame.aux_names.size() * plane);
  const std::vector<float> size(frame.aux.end() - ptrdiff_t(plane), frame.aux.end());
  const auto [lo, hi] = std::minmax_element(size.begin(), size.end());
  EXPECT_GE(*lo, 0.0f);
  EXPECT_EQ(*hi, 1.0f);  // the sigma map over its maximum (the plane recedes: depth varies)
  // Rendering again into the same frame appends the plane once, not twice.
  blur.data->render_input(false, 0, 8, true, frame);
  EXPECT_EQ(frame.aux_names.size(), blur.scene.aux_names.size() + 1);

  // The target is the 8-bit reference blurred by the same sigma map: the blur-size plane's
  // centre times the map's maximum (5.3, the farthest depth's sigma).
  TinyData plain("denoise", "task_blur_plain");
  const std::vector<float> ground_truth = quantize_8bit(plain.data->reference(false, 0));
  const std::vector<float>& target = blur.data->reference(false, 0);
  ASSERT_EQ(target.size(), ground_truth.size());
  EXPECT_NE(target, ground_truth);
  std::vector<float> sigma(size_t(T) * T);
  for (int y = 0; y < T; ++y)
    for (int x = 0; x < T; ++x)
      sigma[size_t(y) * T + x] = float(defocus_stack_sigmas().back()) * size[size_t(y + m) * frame.width + x + m];
  const std::vector<float> expected = defocus_blur({ground_truth, T, T}, sigma);
  for (size_t i = 0; i < target.size(); ++i) EXPECT_NEAR(target[i], expected[i], 1e-5f) << "value " << i;

  // The network sees the plane as its last channel, not whitened.
  DenoiseConfig config = blur.config;
  const ModelShape shape = model_shape(blur.scene, config);
  EXPECT_EQ(shape.layout.names.back(), "condition.blur_size");
  EXPECT_EQ(shape.layout.condition_inputs, std::vector<int>{shape.layout.size() - 1});
  WhiteningStats stats;
  stats.channels.resize(size_t(shape.layout.size()), ChannelWhitening{0, 5, 0.4f, -1, -1, false});
  fix_colour_channels(stats, shape.layout);
  for (float v : {0.0f, 0.25f, 1.0f}) EXPECT_EQ(stats.apply(size_t(shape.layout.size() - 1), v), v);
  // RGBx keeps its own width (the paper's): the condition does not widen it.
  config.features = FeatureSet::Rgbx;
  DenoiseConfig denoise_config = config;
  denoise_config.task = "denoise";
  EXPECT_EQ(model_shape(blur.scene, config).net.first_width, model_shape(blur.scene, denoise_config).net.first_width);
  EXPECT_EQ(model_shape(blur.scene, config).layout.size(), model_shape(blur.scene, denoise_config).layout.size() + 1);
}

TEST(TaskPostProcess, BlurNeedsADepthOutput) {
  const std::string dir = fresh_dir("task_blur_no_depth");
  fs::create_directories(dir);
  std::string source = read_file(kData + "/tiny_stripes.glsl");
  for (const std::string line : {"out float depth;", "depth = hitDistance;"}) source.erase(source.find(line), line.size());
  write_file_atomic(dir + "/tiny_stripes.glsl", source);
  nlohmann::json settings = nlohmann::json::parse(read_file(kData + "/tiny_stripes.json"));
  settings["aux"] = nlohmann::json::array();
  write_file_atomic(dir + "/tiny_stripes.json", settings.dump());
  DenoiseConfig config = tiny_config();
  config.shader = dir + "/tiny_stripes.glsl";
  config.task = "blur";
  try {
    train_denoiser(config, dir + "/model", one_thread());
    ADD_FAILURE() << "blur trained without a depth";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no \"depth\" aux output"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir + "/model/last.ckpt"));
  fs::remove_all(dir);
}

TEST(TaskPostProcess, BlurTrainsAndInferScoresAgainstTheBlurredReference) {
  const std::string out = fresh_dir("task_blur_run");
  DenoiseConfig config = tiny_config(FeatureSet::Trace);
  config.task = "blur";
  train_denoiser(config, out, one_thread());
  EXPECT_EQ(nlohmann::json::parse(read_file(out + "/config.json")).at("config").at("task"), "blur");
  const LoadedDenoiser denoiser(out, "", 1);
  EXPECT_EQ(denoiser.task().name, "blur");
  const auto views = test_views(denoiser.scene(), denoiser.config(), "similar");
  const auto result = denoiser.denoise(views[0], 5);
  const int W = denoiser.window().width, H = denoiser.window().height, m = denoiser.config().margin;
  EXPECT_EQ(result.output.size(), size_t(3) * W * H);
  EXPECT_EQ(result.condition.width, W + 2 * m);
  // The same view and seed give the same condition: every model of a shader is scored alike.
  EXPECT_EQ(denoiser.condition(views[0], 5).blur_sigma, result.condition.blur_sigma);
  const std::vector<float> reference = ReferenceCache::render(test_reference_key(denoiser, views[0], 0),
                                                              denoiser.scene().reference_renderer(), 1).color;
  const std::vector<float> target = denoiser.target(reference, result.condition);
  ASSERT_EQ(target.size(), reference.size());
  EXPECT_NE(target, reference);
  const std::vector<float> ground_truth = quantize_8bit(reference);
  EXPECT_EQ(target, defocus_blur({ground_truth, W, H}, result.condition.cropped(m).blur_sigma));
  fs::remove_all(out);
}

}  // namespace
}  // namespace st
