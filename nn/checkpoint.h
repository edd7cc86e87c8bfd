// SPDX-License-Identifier: MIT
// Checkpoints: one versioned little-endian binary file holding the architecture description,
// a string metadata map, every named parameter with its shape, the optimiser state and a
// checksum. Writes are atomic (temporary file in the same folder, then rename). Loading
// validates everything before touching the model: a truncated, corrupted or mismatched file
// throws one std::runtime_error naming the file and the problem; the model is left unchanged.
//
// Layout (version 1): "STNNCKPT" | u32 version | u64 payload bytes | payload | u64 FNV-1a of payload
// payload: str architecture | u32 #metadata {str key, str value} | u32 #tensors {str name,
//          i32 n c h w, f32 data} | u8 has_optimizer [i64 step, u32 #params {str name, m, v}]
// (str = u32 length + bytes; m and v as f32 arrays of the parameter's size).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "nn/adam.h"
#include "nn/layer.h"

namespace st {

using CheckpointMetadata = std::map<std::string, std::string>;

/// Saves model parameters (plus extra state tensors such as batch-norm statistics, see
/// `extra`), optionally the optimiser, and metadata (train stores shader hash, features, epoch,
/// whitening file there). Throws std::runtime_error if the file cannot be written.
void save_checkpoint(const std::string& path, Module& model, const Adam* optimizer,
                     const CheckpointMetadata& metadata);

/// Loads into `model` (and `optimizer` if given and the file has optimiser state). Throws
/// std::runtime_error when the file is missing, truncated, corrupted, of another version, of
/// another architecture, or lacks / mis-shapes a parameter. Returns the metadata.
CheckpointMetadata load_checkpoint(const std::string& path, Module& model, Adam* optimizer = nullptr);

struct CheckpointInfo {
  uint32_t version = 0;
  std::string architecture;
  CheckpointMetadata metadata;
  std::vector<std::string> tensor_names;
  bool has_optimizer = false;
  int64_t optimizer_step = 0;
};
/// Validates the file and returns its header information without a model (e.g. to build a
/// DenoiseNet from parse_denoise_net_description(info.architecture)).
CheckpointInfo read_checkpoint_info(const std::string& path);

}  // namespace st
