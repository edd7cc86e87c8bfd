// SPDX-License-Identifier: MIT
#include "nn/batch_norm.h"

#include <cmath>
#include <stdexcept>

#include "nn/parallel.h"

namespace st {

BatchNorm2d::BatchNorm2d(int channels, const std::string& name, float epsilon, float momentum)
    : channels_(channels),
      epsilon_(epsilon),
      momentum_(momentum),
      gamma_(name + ".gamma", 1, channels, 1, 1),
      beta_(name + ".beta", 1, channels, 1, 1),
      running_mean_(1, channels, 1, 1),
      running_var_(1, channels, 1, 1),
      name_(name) {
  if (channels <= 0) throw std::invalid_argument("batch norm '" + name + "': channels must be positive");
  gamma_.value.fill(1.0f);
  running_var_.fill(1.0f);
}

std::string BatchNorm2d::describe() const { return "batchnorm " + std::to_string(channels_); }

std::vector<std::pair<std::string, Tensor*>> BatchNorm2d::buffers() {
  return {{name_ + ".running_mean", &running_mean_}, {name_ + ".running_var", &running_var_}};
}

void BatchNorm2d::output_shape(int&, int& c, int&, int&) const {
  if (c != channels_)
    throw std::invalid_argument("batch norm: expected " + std::to_string(channels_) + " channels, got " +
                                std::to_string(c));
}

Tensor BatchNorm2d::forward(const Tensor& x, bool training) {
  if (x.c() != channels_) throw std::invalid_argument("batch norm: input " + x.shape_string() + " has wrong channels");
  Tensor y(x.n(), x.c(), x.h(), x.w());
  const size_t plane = x.plane_size();
  const double count = double(x.n()) * plane;
  if (training) {
    batch_mean_.assign(channels_, 0.0);
    batch_inv_std_.assign(channels_, 0.0);
  }
  parallel_for(size_t(channels_), [&](size_t c) {
    double mean, var;
    if (training) {
      double sum = 0, sq = 0;
      for (int n = 0; n < x.n(); ++n) {
        const float* p = x.plane(n, int(c));
        for (size_t i = 0; i < plane; ++i) sum += p[i];
      }
      mean = sum / count;
      for (int n = 0; n < x.n(); ++n) {
        const float* p = x.plane(n, int(c));
        for (size_t i = 0; i < plane; ++i) sq += (p[i] - mean) * (p[i] - mean);
      }
      var = sq / count;
      batch_mean_[c] = mean;
      batch_inv_std_[c] = 1.0 / std::sqrt(var + epsilon_);
      running_mean_.data()[c] = float(momentum_ * running_mean_.data()[c] + (1 - momentum_) * mean);
      running_var_.data()[c] = float(momentum_ * running_var_.data()[c] + (1 - momentum_) * var);
    } else {
      mean = running_mean_.data()[c];
      var = running_var_.data()[c];
    }
    const double inv_std = 1.0 / std::sqrt(var + epsilon_);
    const float scale = float(gamma_.value.data()[c] * inv_std);
    const float shift = float(beta_.value.data()[c] - mean * gamma_.value.data()[c] * inv_std);
    for (int n = 0; n < x.n(); ++n) {
      const float* p = x.plane(n, int(c));
      float* q = y.plane(n, int(c));
      for (size_t i = 0; i < plane; ++i) q[i] = p[i] * scale + shift;
    }
  });
  return y;
}

// With xh = (x - mean) * inv_std and y = gamma xh + beta over M values per channel:
// dbeta = sum dy, dgamma = sum dy xh, dx = gamma inv_std / M (M dy - dbeta - xh dgamma).
Tensor BatchNorm2d::backward(const Tensor& x, const Tensor& y, const Tensor& grad_y, bool need_grad_x) {
  check_same_shape(y, grad_y, "batch norm backward: output gradient");
  if (int(batch_mean_.size()) != channels_)
    throw std::logic_error("batch norm backward without a preceding training forward");
  Tensor grad_x = need_grad_x ? Tensor(x.n(), x.c(), x.h(), x.w()) : Tensor();
  const size_t plane = x.plane_size();
  const double count = double(x.n()) * plane;
  parallel_for(size_t(channels_), [&](size_t c) {
    const double mean = batch_mean_[c], inv_std = batch_inv_std_[c];
    double sum_dy = 0, sum_dy_xh = 0;
    for (int n = 0; n < x.n(); ++n) {
      const float *p = x.plane(n, int(c)), *g = grad_y.plane(n, int(c));
      for (size_t i = 0; i < plane; ++i) {
        sum_dy += g[i];
        sum_dy_xh += g[i] * (p[i] - mean) * inv_std;
      }
    }
    beta_.grad.data()[c] += float(sum_dy);
    gamma_.grad.data()[c] += float(sum_dy_xh);
    if (!need_grad_x) return;
    const double k = gamma_.value.data()[c] * inv_std / count;
    for (int n = 0; n < x.n(); ++n) {
      const float *p = x.plane(n, int(c)), *g = grad_y.plane(n, int(c));
      float* q = grad_x.plane(n, int(c));
      for (size_t i = 0; i < plane; ++i)
        q[i] = float(k * (count * g[i] - sum_dy - (p[i] - mean) * inv_std * sum_dy_xh));
    }
  });
  return grad_x;
}

}  // namespace st
