// SPDX-License-Identifier: MIT
// Conditional PatchGAN discriminator of the reference, receptive field 34 (paper Appendix D,
// docs/REPRODUCTION.md §19):
//   4x4 stride 2 conv -> 32, leaky ReLU        (no norm)
//   4x4 stride 2 conv -> 64, batch norm, leaky ReLU
//   4x4 stride 1 conv -> 128, batch norm, leaky ReLU
//   4x4 stride 1 conv -> 1 logits
// all VALID. Input (B, condition + image channels, H, W) -> logits (B, 1, h, w); the caller
// concatenates condition and (real or generated) image with concat_channels().
#pragma once

#include <cstdint>

#include "nn/layer.h"

namespace st {

struct PatchGanConfig {
  int input_channels = 6;  // 3 condition + 3 image (temporal: 18)
  int base_width = 32;     // ndf
  uint64_t seed = 0;
};

class PatchGanDiscriminator final : public Module {
 public:
  static constexpr int kReceptiveField = 34;
  explicit PatchGanDiscriminator(const PatchGanConfig& config);
  /// training = true: batch statistics, activations kept for backward().
  Tensor forward(const Tensor& x, bool training = true);
  /// dL/dinput (for the generator's GAN term); adds the parameter gradients.
  Tensor backward(const Tensor& grad_logits);
  std::vector<Parameter*> parameters() override { return net_.parameters(); }
  std::vector<std::pair<std::string, Tensor*>> buffers() override { return net_.buffers(); }
  std::string describe() const override;
  Sequential& layers() { return net_; }

 private:
  PatchGanConfig config_;
  Sequential net_;
};

}  // namespace st
