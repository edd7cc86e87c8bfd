// The denoising protocol: every number that determines a training run, with the two presets.
//
// paper: the reference implementation's protocol (REFERENCE_IMPL.md §2, §4.2, §5.2): 800/80
//        train/validation images, 1200/120 tiles of 320^2 (a quarter of all 6-per-image tiles),
//        batch 6, 400 epochs, Adam 1e-4, 1000-sample references (sigma 0.5), input sigma 0.3.
// quick: a stated small protocol for this 2-core machine: 24/6 images, 64/8 tiles of 64^2
//        (+16-pixel margin), batch 4, 10 epochs (160 steps), Adam 5e-4 (a larger step than
//        the paper's because there are 160 steps instead of 80,000), 128-sample references;
//        the test set keeps the paper's groups with fewer images (2 similar, 1 closer,
//        1 farther). Measured on mandelbrot with the 2 cores shared by other work (load ~14):
//        6.6 min for the trace model, 13 min for RGBx, 29 min for the whole shader in
//        experiments/denoise/run.sh (RESULTS.md).
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "apps/lib/features.h"

namespace st {

struct DenoiseConfig {
  std::string shader;              // path of the .glsl
  std::string preset = "quick";
  FeatureSet features = FeatureSet::Trace;
  int train_images = 24, validation_images = 6;
  int train_tiles = 64, validation_tiles = 8;
  int tile_size = 64;
  int margin = 16;                 // DenoiseNet::kReceptiveRadius: valid convolutions eat it
  int reference_spp = 128;         // 0 = the shader settings' value
  int epochs = 10, batch = 4;
  double learning_rate = 5e-4;
  uint64_t seed = 1;
  std::string loss = "l2";         // l2 | l2+ssim
  int trace_target = 200;
  int test_similar = 2, test_closer = 1, test_farther = 1;

  // What the dataset depends on (tiles, references, whitening): models with equal keys and
  // different feature sets share their tiles.
  std::string dataset_key() const;
};

// The preset's values; throws std::invalid_argument for an unknown preset.
DenoiseConfig preset_config(const std::string& preset);

nlohmann::json to_json(const DenoiseConfig& config);
DenoiseConfig denoise_config_from_json(const nlohmann::json& j);

}  // namespace st
