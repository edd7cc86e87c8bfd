// SPDX-License-Identifier: MIT
// Channel concatenation (for conditional discriminators and the temporal generator) and its
// backward, the split of a gradient back into the parts.
#pragma once

#include <vector>

#include "nn/tensor.h"

namespace st {

/// Concatenates (N, Ci, H, W) tensors along C; all N, H, W must agree (else std::invalid_argument).
Tensor concat_channels(const std::vector<const Tensor*>& parts);
/// Splits (N, sum Ci, H, W) into parts of `channels[i]` channels each: the backward of concat.
std::vector<Tensor> split_channels(const Tensor& x, const std::vector<int>& channels);
/// Crops (N, C, H, W) to the centre (N, C, h, w) window offset by ((H-h)/2, (W-w)/2), e.g. the
/// condition image to the generator's valid output.
Tensor center_crop(const Tensor& x, int h, int w);

}  // namespace st
