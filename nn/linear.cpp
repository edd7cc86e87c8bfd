// SPDX-License-Identifier: MIT
#include "nn/linear.h"

#include <stdexcept>

#include "nn/gemm.h"

namespace st {

Linear::Linear(int in_features, int out_features, bool bias, bool leaky_relu, const std::string& name, float slope)
    : in_(in_features),
      out_(out_features),
      has_bias_(bias),
      leaky_(leaky_relu),
      slope_(slope),
      weight_(name + ".weight", out_features, in_features, 1, 1),
      bias_(name + ".bias", 1, bias ? out_features : 0, 1, 1) {
  if (in_features <= 0 || out_features <= 0)
    throw std::invalid_argument("linear '" + name + "': feature counts must be positive");
}

std::string Linear::describe() const {
  return "linear " + std::to_string(in_) + "->" + std::to_string(out_) + (has_bias_ ? " bias" : "") +
         (leaky_ ? " lrelu" : "");
}

void Linear::output_shape(int&, int& c, int& h, int& w) const {
  if (c * h * w != in_)
    throw std::invalid_argument("linear: expected " + std::to_string(in_) + " input features, got " +
                                std::to_string(c * h * w));
  c = out_;
  h = w = 1;
}

std::vector<Parameter*> Linear::parameters() {
  if (has_bias_) return {&weight_, &bias_};
  return {&weight_};
}

// Rows are samples: Y (N x out) = X (N x in) W^T + b. Batches are small (boids: 1000 x 1920),
// one GEMM each; the layer is not the bottleneck of anything we train.
Tensor Linear::forward(const Tensor& x, bool) {
  if (size_t(x.c()) * x.plane_size() != size_t(in_))
    throw std::invalid_argument("linear " + describe() + ": input " + x.shape_string() + " has wrong size");
  Tensor y(x.n(), out_, 1, 1);
  gemm::multiply_a_bt(gemm::ConstView(x.data(), x.n(), in_, size_t(in_)),
                      gemm::ConstView(weight_.value.data(), out_, in_, size_t(in_)),
                      gemm::View{y.data(), x.n(), out_, size_t(out_)}, false);
  for (int n = 0; n < x.n(); ++n) {
    float* row = y.data() + size_t(n) * out_;
    for (int o = 0; o < out_; ++o) {
      float v = row[o] + (has_bias_ ? bias_.value.data()[o] : 0.0f);
      row[o] = (leaky_ && !(v > 0)) ? v * slope_ : v;
    }
  }
  return y;
}

Tensor Linear::backward(const Tensor& x, const Tensor& y, const Tensor& grad_y, bool need_grad_x) {
  check_same_shape(y, grad_y, "linear backward: output gradient");
  Tensor pre = grad_y;
  if (leaky_)
    for (size_t i = 0; i < pre.size(); ++i)
      if (!(y.data()[i] > 0)) pre.data()[i] *= slope_;
  // dW (out x in) += dY^T X
  gemm::multiply_at_b(gemm::ConstView(pre.data(), x.n(), out_, size_t(out_)),
                      gemm::ConstView(x.data(), x.n(), in_, size_t(in_)),
                      gemm::View{weight_.grad.data(), out_, in_, size_t(in_)}, true);
  if (has_bias_)
    for (int o = 0; o < out_; ++o) {
      double sum = 0;
      for (int n = 0; n < x.n(); ++n) sum += pre.data()[size_t(n) * out_ + o];
      bias_.grad.data()[o] += float(sum);
    }
  if (!need_grad_x) return Tensor();
  Tensor grad_x(x.n(), x.c(), x.h(), x.w());
  gemm::multiply(gemm::ConstView(pre.data(), x.n(), out_, size_t(out_)),
                 gemm::ConstView(weight_.value.data(), out_, in_, size_t(in_)),
                 gemm::View{grad_x.data(), x.n(), in_, size_t(in_)}, false);
  return grad_x;
}

std::unique_ptr<Conv2d> make_conv1d(int in_channels, int out_channels, bool bias, bool leaky_relu,
                                    const std::string& name) {
  Conv2dConfig c;
  c.in_channels = in_channels;
  c.out_channels = out_channels;
  c.kernel = 1;
  c.bias = bias;
  c.leaky_relu = leaky_relu;
  return std::make_unique<Conv2d>(c, name);
}

}  // namespace st
