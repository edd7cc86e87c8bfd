// SPDX-License-Identifier: MIT
#include "nn/pointwise_chain.h"

#include <algorithm>
#include <stdexcept>

#include "nn/conv_kernel.h"
#include "nn/parallel.h"

namespace st {

namespace {

struct alignas(64) Line { float v[16]; };  // makes a buffer of floats 64-byte aligned

// Per-thread buffer of at least `floats` floats, 64-byte aligned.
float* scratch(std::vector<Line>& b, size_t floats) {
  if (b.size() * 16 < floats) b.resize((floats + 15) / 16);
  return b.data()->v;
}

}  // namespace

Tensor pointwise_chain_backward(const std::vector<Conv2d*>& layers, const std::vector<const Tensor*>& activations,
                                const Tensor& grad_y, bool need_grad_x) {
  const size_t count = layers.size();
  if (count == 0 || activations.size() != count + 1)
    throw std::invalid_argument("pointwise_chain_backward: expected one activation per layer plus the input");
  const Tensor& x0 = *activations[0];
  for (size_t l = 0; l < count; ++l) {
    const Conv2dConfig& c = layers[l]->config();
    const Tensor& in = *activations[l];
    const Tensor& out = *activations[l + 1];
    if (c.kernel != 1 || c.stride != 1 || in.c() != c.in_channels || out.c() != c.out_channels ||
        in.n() != x0.n() || in.h() != x0.h() || in.w() != x0.w() || out.n() != x0.n() || out.h() != x0.h() ||
        out.w() != x0.w())
      throw std::invalid_argument("pointwise_chain_backward: layer " + layers[l]->describe() +
                                  " is not 1x1 stride 1 or its activations do not match");
  }
  check_same_shape(*activations[count], grad_y, "pointwise_chain_backward: output gradient");

  const size_t plane = x0.plane_size();
  const size_t runs = (plane + kernel::kPointwiseTaskPixels - 1) / kernel::kPointwiseTaskPixels;
  const size_t tasks = size_t(x0.n()) * runs;
  int widest = 0;
  std::vector<std::vector<float>> weight_partials(count), packed_t(count);
  std::vector<std::vector<double>> bias_partials(count);
  for (size_t l = 0; l < count; ++l) {
    const Conv2dConfig& c = layers[l]->config();
    widest = std::max({widest, c.in_channels, c.out_channels});
    weight_partials[l].resize(tasks * size_t(c.out_channels) * c.in_channels);
    if (layers[l]->bias()) bias_partials[l].resize(tasks * c.out_channels);
    if (l > 0 || need_grad_x) {  // W^T, packed for the input gradient
      std::vector<float> t(size_t(c.out_channels) * c.in_channels);
      const float* w = layers[l]->weight().value.data();
      for (int co = 0; co < c.out_channels; ++co)
        for (int ci = 0; ci < c.in_channels; ++ci) t[size_t(ci) * c.out_channels + co] = w[size_t(co) * c.in_channels + ci];
      packed_t[l] = kernel::pack_weights(t.data(), c.in_channels, c.out_channels, 1);
    }
  }
  Tensor grad_x = need_grad_x ? Tensor::uninitialized(x0.n(), x0.c(), x0.h(), x0.w()) : Tensor();

  const int tap = 0;
  parallel_for(tasks, [&](size_t task) {
    const int n = int(task / runs);
    const size_t p0 = (task % runs) * kernel::kPointwiseTaskPixels;
    const int len = int(std::min(kernel::kPointwiseTaskPixels, plane - p0));
    // Channel pitch of the buffers: a multiple of 16 floats plus 16, as Conv2d::backward's, so
    // the channels' lines spread over the L1 sets.
    const size_t pitch = (size_t(len) + 15) / 16 * 16 + 16;
    thread_local std::vector<Line> mask_buffer, grad_buffers[2];
    float* mask = scratch(mask_buffer, pitch * widest);
    const float* g = grad_y.plane(n, 0) + p0;  // dL/d(output of layer l)
    size_t g_plane = plane;
    for (size_t l = count; l-- > 0;) {
      Conv2d& conv = *layers[l];
      const Conv2dConfig& c = conv.config();
      const float* pre = g;  // dL/d(pre-activation)
      size_t pre_plane = g_plane;
      if (c.leaky_relu) {
        const Tensor& y = *activations[l + 1];
        for (int co = 0; co < c.out_channels; ++co)
          kernel::leaky_backward(g + co * g_plane, y.plane(n, co) + p0, c.leaky_slope, size_t(len), mask + co * pitch);
        pre = mask;
        pre_plane = pitch;
      }
      kernel::WeightGrad wg;
      wg.grad = pre;
      wg.grad_plane = pre_plane;
      wg.input = activations[l]->plane(n, 0) + p0;
      wg.in_plane = plane;
      wg.in_channels = c.in_channels;
      wg.taps = &tap;
      wg.tap_count = 1;
      wg.out_channels = c.out_channels;
      wg.width = len;
      const size_t wsize = size_t(c.out_channels) * c.in_channels;
      kernel::weight_grad_rows(wg, 0, 1, weight_partials[l].data() + task * wsize);
      if (conv.bias())
        for (int co = 0; co < c.out_channels; ++co)
          bias_partials[l][task * c.out_channels + co] = kernel::sum_floats(pre + co * pre_plane, size_t(len));
      if (l == 0 && !need_grad_x) break;
      // dL/d(input of layer l) = W^T pre, into the other gradient buffer (or grad_x).
      float* out = l > 0 ? scratch(grad_buffers[l % 2], pitch * widest) : grad_x.plane(n, 0) + p0;
      kernel::DirectConv dc;
      dc.input = pre;
      dc.in_plane = pre_plane;
      dc.in_channels = c.out_channels;
      dc.taps = &tap;
      dc.tap_count = 1;
      dc.packed = packed_t[l].data();
      dc.out_channels = c.in_channels;
      dc.output = out;
      dc.out_plane = l > 0 ? pitch : plane;
      dc.width = len;
      kernel::direct_conv_rows(dc, 0, 1);
      g = out;
      g_plane = dc.out_plane;
    }
  });

  for (size_t l = 0; l < count; ++l) {
    Conv2d& conv = *layers[l];
    const Conv2dConfig& c = conv.config();
    kernel::add_partials(weight_partials[l].data(), tasks, size_t(c.out_channels) * c.in_channels,
                         conv.weight().grad.data());
    if (conv.bias()) {
      float* db = conv.bias()->grad.data();
      for (int co = 0; co < c.out_channels; ++co) {
        double sum = 0;
        for (size_t task = 0; task < tasks; ++task) sum += bias_partials[l][task * c.out_channels + co];
        db[co] += float(sum);
      }
    }
  }
  return grad_x;
}

}  // namespace st
