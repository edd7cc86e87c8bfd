// One network for several shaders (paper §6.3, `train --shared`): each shader keeps its own
// encoder, layers 1–4 of DenoiseNet (its input channels are its own), and layers 5–13 are
// shared. Training alternates: every epoch trains each shader in turn for one pass over its
// tiles, starting from the shared layers the previous shader left, and, as the released
// implementation rebuilds its graph at every switch, with fresh Adam moments.
//
// The run directory holds an ordinary model directory per shader (DIR/<shader name>/: infer
// and denoise_report read it as any model; its checkpoints hold its encoder with the shared
// layers as they were after its own epoch, and best.ckpt is its best validation epoch), and
// the shared layers after each shader's epoch, DIR/shared-<epoch>-<position>.ckpt (the two
// latest kept). Restartable like train_denoiser: a rerun goes on from the last finished
// shader epoch and computes what an uninterrupted run computes.
#pragma once

#include <string>
#include <vector>

#include "apps/lib/learn/denoise_config.h"
#include "apps/lib/learn/training.h"
#include "nn/checkpoint.h"
#include "nn/model.h"

namespace st {

// `configs`: one per shader, equal but for the shader; each trains config.epochs epochs.
// options.cache_dir, when given, holds each shader's references in <cache_dir>/<shader name>/
// references (the layout of experiments/denoise/run.sh, so a shared run reuses them).
// Throws std::invalid_argument for fewer than two shaders, two of the same name or configs
// that differ in more than the shader.
void train_shared(const std::vector<DenoiseConfig>& configs, const std::string& out_dir, const TrainRunOptions& options);

// Layers 5–13 of `net` from / to a checkpoint of those layers alone (atomic write).
void save_shared_layers(const std::string& path, DenoiseNet& net, const CheckpointMetadata& metadata);
void load_shared_layers(const std::string& path, DenoiseNet& net);

}  // namespace st
