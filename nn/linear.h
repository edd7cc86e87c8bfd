// SPDX-License-Identifier: MIT
// Fully connected layer and the kernel-1 1-D convolution of the boids network.
//
// Linear: input (N, C, H, W) is read as N vectors of C*H*W values (a flatten); output
// (N, out, 1, 1). Weight (out, in, 1, 1), bias (1, out, 1, 1); optional fused leaky ReLU.
// Conv1d (kernel 1): input (N, Cin, 1, L) -> (N, Cout, 1, L); it is a 1x1 Conv2d over a
// 1 x L image, so it reuses Conv2d.
#pragma once

#include <memory>

#include "nn/conv2d.h"
#include "nn/layer.h"

namespace st {

class Linear final : public Layer {
 public:
  Linear(int in_features, int out_features, bool bias, bool leaky_relu, const std::string& name, float slope = 0.2f);
  std::string describe() const override;
  void output_shape(int& n, int& c, int& h, int& w) const override;
  Tensor forward(const Tensor& x, bool training) override;
  Tensor backward(const Tensor& x, const Tensor& y, const Tensor& grad_y, bool need_grad_x) override;
  std::vector<Parameter*> parameters() override;
  Parameter& weight() { return weight_; }
  Parameter* bias() { return has_bias_ ? &bias_ : nullptr; }

 private:
  int in_, out_;
  bool has_bias_, leaky_;
  float slope_;
  Parameter weight_, bias_;
};

/// Kernel-1 1-D convolution over (N, C, 1, L).
std::unique_ptr<Conv2d> make_conv1d(int in_channels, int out_channels, bool bias, bool leaky_relu,
                                    const std::string& name);

}  // namespace st
