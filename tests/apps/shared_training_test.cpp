// One network for several shaders (apps/lib/learn/shared_training.h, paper §6.3): per shader
// a model directory whose layers 5–13 are the shared ones as its own epoch left them, the
// shared layers handed from shader to shader, a resumed run equal to an uninterrupted one,
// and the refusals.
#include "apps/lib/learn/shared_training.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "apps/lib/atomic_file.h"
#include "apps/lib/learn/evaluation.h"
#include "tests/apps/train_fixture.h"

namespace st {
namespace {

namespace fs = std::filesystem;
using namespace testing_train;

const std::string kData = std::string(SHADETRACE_SOURCE_DIR) + "/tests/apps/data";

// tiny_stripes and a variant in other colours, as two shaders of one directory.
std::string two_shaders(const std::string& name) {
  const std::string dir = fresh_dir(name);
  fs::create_directories(dir);
  for (const std::string stem : {"stripes_a", "stripes_b"}) {
    std::string source = read_file(kData + "/tiny_stripes.glsl");
    if (stem == "stripes_b") {
      const std::string colours = "vec3(0.9, 0.3, 0.1), vec3(0.1, 0.4, 0.9)";
      source.replace(source.find(colours), colours.size(), "vec3(0.2, 0.8, 0.3), vec3(0.7, 0.7, 0.1)");
    }
    write_file_atomic(dir + "/" + stem + ".glsl", source);
    std::string settings = read_file(kData + "/tiny_stripes.json");
    settings.replace(settings.find("tiny_stripes.glsl"), 17, stem + ".glsl");
    write_file_atomic(dir + "/" + stem + ".json", settings);
  }
  return dir;
}

std::vector<DenoiseConfig> configs_for(const std::string& dir, int epochs) {
  DenoiseConfig c = tiny_config();
  c.epochs = epochs;
  c.lr_schedule = "constant";
  c.warmup_steps = 0;
  std::vector<DenoiseConfig> configs(2, c);
  configs[0].shader = dir + "/stripes_a.glsl";
  configs[1].shader = dir + "/stripes_b.glsl";
  return configs;
}

// The values of layers `first`..`last` of a DenoiseNet, read from a whole checkpoint or (with
// shared_file) from a checkpoint of the shared layers alone.
std::vector<float> layers_of(const std::string& checkpoint, int first, int last, const std::string& shared_file = "") {
  DenoiseNet net(parse_denoise_net_description(read_checkpoint_info(checkpoint).architecture));
  load_checkpoint(checkpoint, net);
  if (!shared_file.empty()) {
    for (Parameter* p : net.parameters()) p->value.fill(0.0f);
    load_shared_layers(shared_file, net);
  }
  std::vector<float> values;
  for (Parameter* p : net.parameters()) {
    const int layer = std::stoi(p->name.substr(5, p->name.find('.') - 5));
    if (layer >= first && layer <= last) values.insert(values.end(), p->value.data(), p->value.data() + p->value.size());
  }
  return values;
}

TEST(SharedTraining, EachShaderHasItsEncoderAndTheSharedLayers) {
  const std::string data = two_shaders("shared_data"), out = fresh_dir("shared_run");
  train_shared(configs_for(data, 2), out, one_thread());
  const std::string a = out + "/stripes_a/last.ckpt", b = out + "/stripes_b/last.ckpt";
  EXPECT_EQ(read_checkpoint_info(a).metadata.at("epoch"), "2");
  EXPECT_EQ(read_checkpoint_info(b).metadata.at("epoch"), "2");
  // The shared layers as each shader's last epoch left them; the older files are gone.
  EXPECT_EQ(layers_of(a, 5, 13), layers_of(a, 5, 13, out + "/shared-1-0.ckpt"));
  EXPECT_EQ(layers_of(b, 5, 13), layers_of(b, 5, 13, out + "/shared-1-1.ckpt"));
  EXPECT_NE(layers_of(a, 5, 13), layers_of(b, 5, 13));  // b trained them further
  EXPECT_FALSE(fs::exists(out + "/shared-0-0.ckpt"));
  EXPECT_NE(layers_of(a, 1, 4), layers_of(b, 1, 4));  // encoders of their own
  // Each directory is a model infer runs.
  const LoadedDenoiser denoiser(out + "/stripes_b", "", 1);
  EXPECT_EQ(denoiser.denoise(test_views(denoiser.scene(), denoiser.config(), "similar")[0], 3).output.size(),
            size_t(3) * denoiser.window().width * denoiser.window().height);
  fs::remove_all(out);

  // Stopped after the first epoch and run again to the second: what the straight run made.
  const std::string resumed = fresh_dir("shared_resumed"), straight = fresh_dir("shared_straight");
  train_shared(configs_for(data, 2), straight, one_thread());
  train_shared(configs_for(data, 1), resumed, one_thread());
  train_shared(configs_for(data, 2), resumed, one_thread());
  for (const char* s : {"/stripes_a/last.ckpt", "/stripes_b/last.ckpt"})
    EXPECT_EQ(parameters_of(straight + s), parameters_of(resumed + s)) << s;
  // A finished run committed without its last.ckpt files (experiments/denoise/run.sh) is
  // finished: run again, it trains nothing.
  const std::vector<float> best = parameters_of(straight + "/stripes_b/best.ckpt");
  for (const char* s : {"/stripes_a/last.ckpt", "/stripes_b/last.ckpt"}) fs::remove(straight + s);
  EXPECT_NO_THROW(train_shared(configs_for(data, 2), straight, one_thread()));
  EXPECT_FALSE(fs::exists(straight + "/stripes_a/last.ckpt"));
  EXPECT_EQ(parameters_of(straight + "/stripes_b/best.ckpt"), best);
  fs::remove_all(resumed);
  fs::remove_all(straight);
  fs::remove_all(data);
}

TEST(SharedTraining, RefusesWhatIsNotASharedRun) {
  const std::string data = two_shaders("shared_refuse"), out = fresh_dir("shared_refuse_run");
  std::vector<DenoiseConfig> configs = configs_for(data, 1);
  EXPECT_THROW(train_shared({configs[0]}, out, one_thread()), std::invalid_argument);
  EXPECT_THROW(train_shared({configs[0], configs[0]}, out, one_thread()), std::invalid_argument);
  configs[1].learning_rate *= 2;
  EXPECT_THROW(train_shared(configs, out, one_thread()), std::invalid_argument);
  fs::remove_all(data);
  fs::remove_all(out);
}

}  // namespace
}  // namespace st
