// SPDX-License-Identifier: MIT
#include "nn/activations.h"

#include <cmath>

#include "nn/parallel.h"

namespace st {

namespace {
constexpr size_t kChunk = 1 << 16;

// Applies fn(i) over [0, count) in fixed chunks on the pool.
template <typename Fn>
void for_each_chunked(size_t count, Fn fn) {
  parallel_for((count + kChunk - 1) / kChunk, [&](size_t t) {
    const size_t end = std::min(count, (t + 1) * kChunk);
    for (size_t i = t * kChunk; i < end; ++i) fn(i);
  });
}
}  // namespace

float sigmoid(float x) {
  if (x >= 0) return 1.0f / (1.0f + std::exp(-x));
  const float e = std::exp(x);
  return e / (1.0f + e);
}

std::string LeakyRelu::describe() const { return "lrelu " + std::to_string(slope_).substr(0, 4); }

Tensor LeakyRelu::forward(const Tensor& x, bool) {
  Tensor y(x.n(), x.c(), x.h(), x.w());
  const float* in = x.data();
  float* out = y.data();
  const float s = slope_;
  for_each_chunked(x.size(), [&](size_t i) { out[i] = in[i] > 0 ? in[i] : in[i] * s; });
  return y;
}

Tensor LeakyRelu::backward(const Tensor& x, const Tensor&, const Tensor& grad_y, bool need_grad_x) {
  if (!need_grad_x) return Tensor();
  check_same_shape(x, grad_y, "lrelu backward: output gradient");
  Tensor g(x.n(), x.c(), x.h(), x.w());
  const float *in = x.data(), *gy = grad_y.data();
  float* gx = g.data();
  const float s = slope_;
  for_each_chunked(x.size(), [&](size_t i) { gx[i] = in[i] > 0 ? gy[i] : gy[i] * s; });
  return g;
}

Tensor Sigmoid::forward(const Tensor& x, bool) {
  Tensor y(x.n(), x.c(), x.h(), x.w());
  const float* in = x.data();
  float* out = y.data();
  for_each_chunked(x.size(), [&](size_t i) { out[i] = sigmoid(in[i]); });
  return y;
}

Tensor Sigmoid::backward(const Tensor& x, const Tensor& y, const Tensor& grad_y, bool need_grad_x) {
  if (!need_grad_x) return Tensor();
  check_same_shape(y, grad_y, "sigmoid backward: output gradient");
  Tensor g(x.n(), x.c(), x.h(), x.w());
  const float *out = y.data(), *gy = grad_y.data();
  float* gx = g.data();
  for_each_chunked(x.size(), [&](size_t i) { gx[i] = gy[i] * out[i] * (1.0f - out[i]); });
  return g;
}

}  // namespace st
