// SPDX-License-Identifier: MIT
// Batch normalisation over (N, H, W) per channel, as the PatchGAN discriminator uses it.
// Training: batch mean and biased variance; running averages updated with `momentum`
// (running = momentum*running + (1-momentum)*batch, TensorFlow's convention).
// Inference: the running averages. Parameters gamma (scale) and beta (shift), (1, C, 1, 1).
#pragma once

#include "nn/layer.h"

namespace st {

class BatchNorm2d final : public Layer {
 public:
  BatchNorm2d(int channels, const std::string& name, float epsilon = 1e-5f, float momentum = 0.99f);
  std::string describe() const override;
  void output_shape(int& n, int& c, int& h, int& w) const override;
  Tensor forward(const Tensor& x, bool training) override;
  /// Uses the batch statistics of the last training forward.
  Tensor backward(const Tensor& x, const Tensor& y, const Tensor& grad_y, bool need_grad_x) override;
  std::vector<Parameter*> parameters() override { return {&gamma_, &beta_}; }
  std::vector<std::pair<std::string, Tensor*>> buffers() override;
  /// Running mean and variance, (1, C, 1, 1) each (checkpoint buffers, not trained).
  Tensor& running_mean() { return running_mean_; }
  Tensor& running_var() { return running_var_; }

 private:
  int channels_;
  float epsilon_, momentum_;
  Parameter gamma_, beta_;
  Tensor running_mean_, running_var_;
  std::string name_;
  std::vector<double> batch_mean_, batch_inv_std_;
};

}  // namespace st
