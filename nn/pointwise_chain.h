// SPDX-License-Identifier: MIT
// Backward of a run of consecutive 1x1 stride-1 convolutions (the DenoiseNet's layers 1-4 and
// 10-13) in one pass per run of pixels: each layer's activation mask, weight, bias and input
// gradients are computed from per-thread buffers that stay in L2, and the gradient between two
// layers of the run never goes to memory. Tasks, kernels and summation order are those of
// Conv2d::backward, so the result is bit-identical to calling it layer by layer.
#pragma once

#include <vector>

#include "nn/conv2d.h"

namespace st {

/// layers[0..L): the run, in forward order, each a 1x1 stride-1 Conv2d. activations[0] is the
/// run's input, activations[l + 1] the output of layers[l]; grad_y is dL/d(activations[L]).
/// Adds into every layer's parameter gradients; returns dL/d(activations[0]) when need_grad_x,
/// else an empty Tensor. Throws std::invalid_argument on a layer that is not 1x1 stride 1 or on
/// mismatched shapes.
Tensor pointwise_chain_backward(const std::vector<Conv2d*>& layers, const std::vector<const Tensor*>& activations,
                                const Tensor& grad_y, bool need_grad_x);

}  // namespace st
