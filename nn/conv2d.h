// SPDX-License-Identifier: MIT
// 2-D convolution (cross-correlation, as in every DL framework) with optional fused bias and
// leaky ReLU. Input (N, Cin, H, W) -> output (N, Cout, Ho, Wo).
//
// Valid padding: Ho = (H - d*(k-1) - 1)/s + 1. Same padding: Ho = ceil(H/s), zeros added as
// TensorFlow does (total pad = max((Ho-1)*s + d*(k-1) + 1 - H, 0), the smaller half on top/left).
// Weights are stored (Cout, Cin, k, k); bias (1, Cout, 1, 1). Supported: any k, dilation and
// padding with stride 1 (fast path), and stride > 1 (the PatchGAN's 4x4 stride-2 layers).
#pragma once

#include <memory>
#include <string>

#include "nn/layer.h"

namespace st {

enum class Padding { Valid, Same };
const char* padding_name(Padding p);
/// "valid" | "same"; throws std::invalid_argument on anything else.
Padding parse_padding(const std::string& s);

struct Conv2dConfig {
  int in_channels = 0;
  int out_channels = 0;
  int kernel = 1;     // square kernel k x k
  int stride = 1;
  int dilation = 1;
  Padding padding = Padding::Valid;
  bool bias = true;
  bool leaky_relu = false;  // fused max(x, slope*x) after the bias
  float leaky_slope = 0.2f;
};

class Conv2d final : public Layer {
 public:
  /// `name` prefixes the parameter names ("<name>.weight", "<name>.bias").
  Conv2d(const Conv2dConfig& config, const std::string& name);
  std::string describe() const override;
  void output_shape(int& n, int& c, int& h, int& w) const override;
  Tensor forward(const Tensor& x, bool training) override;
  Tensor backward(const Tensor& x, const Tensor& y, const Tensor& grad_y, bool need_grad_x) override;
  std::vector<Parameter*> parameters() override;

  const Conv2dConfig& config() const { return config_; }
  Parameter& weight() { return *weight_; }
  const Parameter& weight() const { return *weight_; }
  Parameter* bias() { return bias_.get(); }
  const Parameter* bias() const { return bias_.get(); }
  /// Multiply-adds of one forward pass on an input of this size (for GFLOP/s figures).
  double forward_macs(int n, int h, int w) const;

 private:
  Conv2dConfig config_;
  std::unique_ptr<Parameter> weight_, bias_;
};

}  // namespace st
