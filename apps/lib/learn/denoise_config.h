// The denoising protocol: every number that determines a training run, with the presets.
// `train --show-config` prints them for a preset and its overrides; each model's
// config.json records them.
//
// paper: the reference implementation's protocol (paper §4, Appendix C): 800/80 train /
//        validation images, 1200/120 tiles of 320^2, batch 6, 400 epochs (80,000 steps), Adam
//        1e-4, 1000-sample references (sigma 0.5), input sigma 0.3, the released per-shader
//        trace subsampling, 30 full test frames. About two days per model on 2 cores.
// cpu:   the paper's protocol scaled to one model per 40 minutes of these 2 cores (a session
//        is 180 minutes). Deviations, each with its reason:
//        - tiles of 128^2 instead of 320^2 (1200/120 of them, as the paper): a step of 6
//          tiles costs 6x less, and 128^2 still holds the 64-pixel receptive field;
//        - 400/40 images instead of 800/80: the tiles are 6x smaller, so 400 images still
//          offer 35 candidates each (14,000) for 1200 picks;
//        - 24 epochs (4,800 steps) instead of 400: the step budget of a session; Adam at 2e-4
//          (twice the paper's) with a 200-step warm-up and cosine decay to 0, so that the
//          short run ends annealed instead of at the noisy constant-rate plateau;
//        - no uniform quarter of tiles (as the paper); references at the settings' 1000
//          samples, test frames as the paper (20 similar, 5 closer, 5 farther, full 960x640).
// quick: a stated small protocol for this 2-core machine: 48/8 images, 256/32 tiles of 64^2
//        (+16-pixel margin; a quarter of them drawn uniformly, the rest by the paper's rule),
//        batch 4, 10 epochs (640 steps), Adam 5e-4 (a larger step than the paper's because
//        there are 640 steps instead of 80,000), 32-sample training references (an L2 loss
//        against unbiased noisy targets learns the same mean; more tiles beat cleaner ones at
//        this budget) and 128-sample test references over the centred 320x320 window of each
//        test image; the test set keeps the paper's groups with fewer images (2 similar,
//        1 closer, 1 farther); uniform subsampling to 200 channels.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "apps/lib/learn/features.h"
#include "apps/lib/learn/shader_setup.h"

namespace st {

struct DenoiseConfig {
  std::string shader;              // path of the .glsl
  std::string task = "denoise";    // denoise | simplified (shader_setup.h load_task_scene)
  std::string preset = "quick";
  FeatureSet features = FeatureSet::Trace;
  int train_images = 48, validation_images = 8;
  int train_tiles = 256, validation_tiles = 32;
  int tile_size = 64;
  double uniform_tile_fraction = 0.25;  // share of the tiles drawn uniformly (tile_selection.h)
  int margin = 16;                 // DenoiseNet::kReceptiveRadius: valid convolutions eat it
  int reference_spp = 32;          // training and validation tiles; 0 = the shader settings' value
  int test_reference_spp = 128;    // test images; 0 = the shader settings' value
  int test_window = 320;           // side of the centred square evaluated per test image; 0 = all
  int epochs = 10, batch = 4;
  double learning_rate = 5e-4;
  // data_seed: the data (cameras of every split, tiles, references, test inputs), shared by
  // every model of a shader; seed: the training (weights, tile order, input jitter), varied
  // to measure run-to-run spread on the same data.
  uint64_t data_seed = 1;
  uint64_t seed = 1;
  std::string loss = "l2";         // l2 | l2+ssim
  // The conditional PatchGAN of the paper's §5.2 (nn/discriminator.h): the generator's loss
  // adds gan_weight · CE(D(condition, output), real); 0 trains without it. The released
  // simplified-shader runs use 0.05, with the discriminator updated on every
  // discriminator_interval-th generator step.
  double gan_weight = 0;
  int discriminator_interval = 8;
  // A temporal model (paper Appendix F; temporal_training.h): > 0 trains on sequences of this
  // many frames at t0 + i/30 of one tile (the paper's 8), the first two given as their
  // references and the others generated in turn from the two before; `batch` then counts
  // sequences and train_tiles / validation_tiles are sequences too. With gan_weight > 0 the
  // GAN term is the temporal PatchGAN's (and the spatial one's too for a simplified shader).
  int temporal_frames = 0;
  // How a temporal generator's layers 2-4 start (nn/model.h): "xavier" as released, or
  // "identity" as a per-frame model's (the previous frames' planes with zero weights).
  std::string temporal_init = "xavier";
  // Learning-rate schedule over all steps: constant, cosine (to 0 at the last step) or step
  // (×0.1 at 50% and 75%), after a linear warm-up from 0 over `warmup_steps`.
  std::string lr_schedule = "constant";
  int warmup_steps = 0;
  // The trace (shader_setup.h TraceChoice): "shader" = the settings' released subsampling.
  std::string trace_strategy = "uniform";
  int trace_target = kDefaultTraceLength;
  std::string trace_order = "program";
  bool emulate_branches = false;   // paper Appendix G (compiler/passes/emulate_branches.h)
  // Ablation switches (both true is the released behaviour): ours sees every RGBx input;
  // whitening uses the released edge cases (runtime/whitening.h).
  bool ours_includes_rgbx = true;
  bool released_whitening_edge_cases = true;
  int test_similar = 2, test_closer = 1, test_farther = 1;

  // What the tile selection depends on (the images, the tile grid and budget, the data seed;
  // not the references' samples, which are rendered afterwards): models with equal keys share
  // their tiles, whatever their feature sets, training seeds or reference samples.
  std::string tile_selection_key() const;
  TraceChoice trace_choice() const {
    return {trace_strategy, trace_target, trace_order, ours_includes_rgbx, emulate_branches};
  }
};

// The learning rate at 0-based step `step` of `total_steps`.
double scheduled_learning_rate(const DenoiseConfig& config, long step, long total_steps);

// The preset's values; throws std::invalid_argument for an unknown preset.
DenoiseConfig preset_config(const std::string& preset);

nlohmann::json to_json(const DenoiseConfig& config);
DenoiseConfig denoise_config_from_json(const nlohmann::json& j);

}  // namespace st
