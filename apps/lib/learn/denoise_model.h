// What a model directory holds besides checkpoints, and the steps that train and infer share:
// the feature layout, the network's shape (the RGBx/RGB first-layer width matched to the
// trace model's weight count at the full trace length), and whitened input tensors.
//
// A model directory: config.json (the DenoiseConfig and derived shape), tiles.json,
// whitening.txt, last.ckpt, best.ckpt, log.csv, loss.png (and references/ by default).
#pragma once

#include <memory>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "apps/lib/learn/denoise_config.h"
#include "apps/lib/learn/features.h"
#include "apps/lib/learn/shader_setup.h"
#include "nn/checkpoint.h"
#include "nn/model.h"
#include "nn/tensor.h"
#include "runtime/whitening.h"

namespace st {

struct ModelShape {
  FeatureLayout layout;
  DenoiseNetConfig net;
};

// Layout and network configuration of `config` on `scene`.
ModelShape model_shape(const DenoiseScene& scene, const DenoiseConfig& config);

// The whitening tag: shader scene hash, feature set and channel names, so statistics from
// another shader or trace cannot be used by mistake.
std::string whitening_tag(const DenoiseScene& scene, const FeatureLayout& layout);

// The reference implementation's variant (docs/REPRODUCTION.md §15): NaN -> 0, range within
// the observed extremes; colour channels fixed to z = 2c - 1, a task's condition channels
// (task.h) passed through as they are.
WhiteningOptions denoise_whitening_options(const DenoiseConfig& config);
void fix_colour_channels(WhiteningStats& stats, const FeatureLayout& layout);

// What train writes into every checkpoint to name the model it belongs to (features, scene
// hash, trace hash), and the check made before a checkpoint is loaded: one copied from
// another model of the same architecture (another shader, trace or feature set) would load
// without complaint and give a wrong picture. Keys a checkpoint lacks (older ones have no
// trace hash) are not checked. Throws std::runtime_error naming the path.
CheckpointMetadata checkpoint_identity(const DenoiseScene& scene, FeatureSet features);
void require_own_checkpoint(const std::string& path, const DenoiseScene& scene, FeatureSet features);

// What config.json records of the trace a model learnt from ("trace"): the pipeline options as
// they were resolved (the strategy after "shader", every_nth from the settings, the order,
// the target, emulation, whether outputs are kept) and the channel counts. With the trace
// hash it is what a model is checked against before it is used.
nlohmann::json trace_record(const DenoiseScene& scene, const DenoiseConfig& config);

// Refuses a model (`stored`: its config.json) whose recorded trace differs from the one the
// compiler now produces for `scene`: first the record, field by field, so the message names
// what changed, then the trace hash (which channels, in which order, emulated or not).
// Records and hashes an older config.json lacks are not checked. Throws std::runtime_error
// naming `config_path` and ending with `advice`.
void require_same_trace(const nlohmann::json& stored, const DenoiseScene& scene, const DenoiseConfig& config,
                        const std::string& config_path, const std::string& advice);

// Fills image `b` of `input` from `frame` and whitens it in place; with
// `trace_already_there` only the channels that are not trace channels (the trace went
// straight into `input`: whiten_trace_as_stored).
void fill_whitened(const Frame& frame, const FeatureLayout& layout, const WhiteningStats& stats, Tensor& input,
                   int b, bool trace_already_there = false);

// Points `request`'s trace (of `trace_channels` channels) at image `b` of `input` with each
// channel's whitening as its PlaneTransform, so that the executor stores the trace whitened
// where the network reads it: no trace frame, no second pass over it. The frame rendered then
// lacks a trace, and fill_whitened(..., true) adds the rest.
void whiten_trace_as_stored(RenderRequest& request, size_t trace_channels, const FeatureLayout& layout,
                            const WhiteningStats& stats, Tensor& input, int b);

}  // namespace st
