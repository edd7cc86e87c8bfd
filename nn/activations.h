// SPDX-License-Identifier: MIT
// Element-wise layers: leaky ReLU and sigmoid. Shape-preserving.
#pragma once

#include "nn/layer.h"

namespace st {

/// y = max(x, slope*x) for 0 < slope < 1. At x = 0 the gradient is taken as `slope`.
class LeakyRelu final : public Layer {
 public:
  explicit LeakyRelu(float slope = 0.2f) : slope_(slope) {}
  std::string describe() const override;
  void output_shape(int&, int&, int&, int&) const override {}
  Tensor forward(const Tensor& x, bool training) override;
  Tensor backward(const Tensor& x, const Tensor& y, const Tensor& grad_y, bool need_grad_x) override;

 private:
  float slope_;
};

/// y = 1 / (1 + exp(-x)), computed without overflow for large |x|.
class Sigmoid final : public Layer {
 public:
  std::string describe() const override { return "sigmoid"; }
  void output_shape(int&, int&, int&, int&) const override {}
  Tensor forward(const Tensor& x, bool training) override;
  Tensor backward(const Tensor& x, const Tensor& y, const Tensor& grad_y, bool need_grad_x) override;
};

float sigmoid(float x);

}  // namespace st
