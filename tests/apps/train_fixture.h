// What the end-to-end tests of train and infer share: the tiny shader, the binaries, a fresh
// directory per test, running a command for its exit status, the smallest training
// configuration and a checkpoint's weights.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "apps/lib/learn/denoise_config.h"
#include "apps/lib/learn/training.h"
#include "nn/checkpoint.h"
#include "nn/model.h"

namespace st::testing_train {

inline const std::string kShader = std::string(SHADETRACE_SOURCE_DIR) + "/tests/apps/data/tiny_stripes.glsl";
inline const std::string kTrain = std::string(SHADETRACE_BINARY_DIR) + "/apps/train";
inline const std::string kInfer = std::string(SHADETRACE_BINARY_DIR) + "/apps/infer";

// A new empty directory under the system's temporary folder, named for the test and process.
inline std::string fresh_dir(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("shadetrace_apps_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir.string();
}

// The exit status of a shell command (-1 when it did not exit).
inline int run(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Two 8x8 training tiles, one validation tile, 4-spp references, one step per epoch.
inline DenoiseConfig tiny_config(FeatureSet features = FeatureSet::Trace) {
  DenoiseConfig c = preset_config("quick");
  c.shader = kShader;
  c.features = features;
  c.train_images = 2;
  c.validation_images = 1;
  c.train_tiles = 2;
  c.validation_tiles = 1;
  c.tile_size = 8;
  c.reference_spp = 4;
  c.batch = 1;
  c.epochs = 1;
  c.test_similar = c.test_closer = c.test_farther = 1;
  return c;
}

inline TrainRunOptions one_thread() {
  TrainRunOptions o;
  o.threads = 1;
  return o;
}

// Every weight of a DenoiseNet checkpoint, in parameter order.
inline std::vector<float> parameters_of(const std::string& checkpoint) {
  DenoiseNet net(parse_denoise_net_description(read_checkpoint_info(checkpoint).architecture));
  load_checkpoint(checkpoint, net);
  std::vector<float> all;
  for (Parameter* p : net.parameters()) all.insert(all.end(), p->value.data(), p->value.data() + p->value.size());
  return all;
}

}  // namespace st::testing_train
