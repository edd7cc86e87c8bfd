// train --task simplified (paper §5.2): the input, its trace and aux come from the settings'
// simplified variant, the references from the full shader; the model records the task and
// infer scores against the full shader's references.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "apps/lib/atomic_file.h"
#include "apps/lib/learn/evaluation.h"
#include "apps/lib/learn/shader_setup.h"
#include "tests/apps/train_fixture.h"

namespace st {
namespace {

namespace fs = std::filesystem;
using namespace testing_train;

const std::string kData = std::string(SHADETRACE_SOURCE_DIR) + "/tests/apps/data";

// tiny_stripes and a variant without its rings, named as its simplified variant.
std::string stripes_with_simplified(const std::string& name, bool name_it = true) {
  const std::string dir = fresh_dir(name);
  fs::create_directories(dir);
  fs::copy_file(kData + "/tiny_stripes.glsl", dir + "/tiny_stripes.glsl");
  std::string source = read_file(kData + "/tiny_stripes.glsl");
  const std::string rings = "float rings = 0.5 + 0.5 * cos(length(p) * 2.0);";
  source.replace(source.find(rings), rings.size(), "float rings = 1.0;");
  write_file_atomic(dir + "/tiny_stripes_simplified.glsl", source);
  nlohmann::json settings = nlohmann::json::parse(read_file(kData + "/tiny_stripes.json"));
  if (name_it) settings["simplified"] = "tiny_stripes_simplified.glsl";
  write_file_atomic(dir + "/tiny_stripes.json", settings.dump());
  return dir;
}

TEST(TaskSimplified, InputFromTheVariantReferencesFromTheFullShader) {
  const std::string dir = stripes_with_simplified("task_scene");
  const DenoiseScene plain = load_task_scene(dir + "/tiny_stripes.glsl", "denoise", {"full"});
  EXPECT_EQ(plain.target_renderer, nullptr);
  EXPECT_EQ(plain.target_hash, plain.scene_hash);

  const DenoiseScene task = load_task_scene(dir + "/tiny_stripes.glsl", "simplified", {"full"});
  EXPECT_EQ(fs::path(task.shader_path).filename(), "tiny_stripes_simplified.glsl");
  ASSERT_NE(task.target_renderer, nullptr);
  EXPECT_EQ(task.target_hash, plain.scene_hash);  // references are the full shader's
  EXPECT_NE(task.scene_hash, plain.scene_hash);   // the model's input is not
  RenderRequest r = task.request(task.views("validation", 1, 1)[0], 1);
  r.trace = false;
  const Frame input = task.renderer->render(r), target = task.reference_renderer().render(r);
  EXPECT_EQ(target.color, plain.renderer->render(r).color);
  EXPECT_NE(input.color, target.color);
  fs::remove_all(dir);
}

TEST(TaskSimplified, RefusesWithoutAVariantOrForAnUnknownTask) {
  const std::string dir = stripes_with_simplified("task_refuse", false);
  try {
    load_task_scene(dir + "/tiny_stripes.glsl", "simplified");
    ADD_FAILURE() << "no simplified variant named";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("tiny_stripes.json names no simplified variant"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_task_scene(dir + "/tiny_stripes.glsl", "no_such_task"), std::runtime_error);
  fs::remove_all(dir);
}

TEST(TaskSimplified, TrainsRecordsTheTaskAndInferScoresAgainstTheFullShader) {
  const std::string data = stripes_with_simplified("task_train_data");
  const std::string out = fresh_dir("task_train_run");
  DenoiseConfig config = tiny_config(FeatureSet::Trace);
  config.shader = data + "/tiny_stripes.glsl";
  config.task = "simplified";
  train_denoiser(config, out, one_thread());
  const nlohmann::json stored = nlohmann::json::parse(read_file(out + "/config.json"));
  EXPECT_EQ(stored.at("config").at("task"), "simplified");

  const LoadedDenoiser denoiser(out, "", 1);
  EXPECT_EQ(denoiser.config().task, "simplified");
  ASSERT_NE(denoiser.scene().target_renderer, nullptr);
  const auto views = test_views(denoiser.scene(), denoiser.config(), "similar");
  EXPECT_EQ(test_reference_key(denoiser, views[0], 0).scene_hash, denoiser.scene().target_hash);
  EXPECT_EQ(denoiser.denoise(views[0], 5).output.size(),
            size_t(3) * denoiser.window().width * denoiser.window().height);
  fs::remove_all(data);
  fs::remove_all(out);
}

}  // namespace
}  // namespace st
