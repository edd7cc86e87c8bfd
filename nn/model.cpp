// SPDX-License-Identifier: MIT
#include "nn/model.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "nn/init.h"

namespace st {

namespace {
constexpr int kDilations[5] = {1, 2, 4, 8, 1};

Conv2dConfig conv_config(int in, int out, int kernel, int dilation, Padding padding, bool bias, bool leaky) {
  Conv2dConfig c;
  c.in_channels = in;
  c.out_channels = out;
  c.kernel = kernel;
  c.dilation = dilation;
  c.padding = padding;
  c.bias = bias;
  c.leaky_relu = leaky;
  return c;
}
}  // namespace

DenoiseNet::DenoiseNet(const DenoiseNetConfig& config) : config_(config) {
  const auto& c = config;
  if (c.input_channels <= 0 || c.first_width <= 0 || c.width <= 0 || c.output_channels <= 0)
    throw std::invalid_argument("DenoiseNet: channel counts must be positive");
  const int w = c.width;
  auto add = [&](const Conv2dConfig& cc, const std::string& name) {
    auto conv = std::make_unique<Conv2d>(cc, name);
    net_.add(std::move(conv));
  };
  add(conv_config(c.input_channels, c.first_width, 1, 1, c.padding, false, false), "layer1");
  for (int i = 0; i < 3; ++i)
    add(conv_config(i == 0 ? c.first_width : w, w, 1, 1, c.padding, true, true), "layer" + std::to_string(2 + i));
  for (int i = 0; i < 5; ++i)
    add(conv_config(w, w, 3, kDilations[i], c.padding, true, true), "layer" + std::to_string(5 + i));
  for (int i = 0; i < 3; ++i) add(conv_config(w, w, 1, 1, c.padding, true, true), "layer" + std::to_string(10 + i));
  add(conv_config(w, c.output_channels, 1, 1, c.padding, true, false), "layer13");

  InitRng rng(c.seed);
  for (size_t i = 0; i < net_.size(); ++i) {
    auto& conv = static_cast<Conv2d&>(net_.layer(i));
    if (c.init == InitScheme::Xavier || i == net_.size() - 1)
      xavier_uniform_init(conv, rng);
    else if (i == 0)
      passthrough_init(conv, c.colour_inputs.data(), int(c.colour_inputs.size()));
    else
      identity_init(conv);
  }
}

Tensor DenoiseNet::forward(const Tensor& x) { return net_.forward(x, true); }

Tensor DenoiseNet::infer(const Tensor& x) { return net_.forward(x, false); }

Tensor DenoiseNet::backward(const Tensor& grad_out, bool want_input_grad) {
  return net_.backward(grad_out, want_input_grad);
}

std::string DenoiseNet::describe() const {
  const auto& c = config_;
  return "DenoiseNet(N=" + std::to_string(c.input_channels) + ",K=" + std::to_string(c.first_width) +
         ",width=" + std::to_string(c.width) + ",out=" + std::to_string(c.output_channels) +
         ",padding=" + padding_name(c.padding) + ")";
}

int DenoiseNet::output_size(int input_size) const {
  return config_.padding == Padding::Valid ? input_size - 2 * kReceptiveRadius : input_size;
}

double DenoiseNet::forward_macs(int b, int h, int w) const {
  double total = 0;
  int n = b, c = config_.input_channels;
  for (size_t i = 0; i < net_.size(); ++i) {
    const auto& conv = static_cast<const Conv2d&>(net_.layer(i));
    total += conv.forward_macs(n, h, w);
    conv.output_shape(n, c, h, w);
  }
  return total;
}

size_t DenoiseNet::parameter_count_for(const DenoiseNetConfig& c) {
  const size_t n = c.input_channels, k = c.first_width, w = c.width, o = c.output_channels;
  return n * k                       // feature reduction, no bias
         + (k * w + w)               // layer 2
         + 2 * (w * w + w)           // layers 3-4
         + 5 * (9 * w * w + w)       // dilated 3x3
         + 3 * (w * w + w)           // layers 10-12
         + (w * o + o);              // output
}

DenoiseNetConfig parse_denoise_net_description(const std::string& text) {
  DenoiseNetConfig c;
  char padding[16] = {};
  if (std::sscanf(text.c_str(), "DenoiseNet(N=%d,K=%d,width=%d,out=%d,padding=%15[a-z])", &c.input_channels,
                  &c.first_width, &c.width, &c.output_channels, padding) != 5)
    throw std::runtime_error("not a DenoiseNet architecture description: '" + text + "'");
  try {
    c.padding = parse_padding(padding);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(std::string("DenoiseNet description: ") + e.what());
  }
  DenoiseNet check(c);  // validates the sizes
  if (check.describe() != text) throw std::runtime_error("not a DenoiseNet architecture description: '" + text + "'");
  return c;
}

int width_for_baseline(int n_full, int m) {
  if (n_full <= 0 || m <= 0) throw std::invalid_argument("width_for_baseline: channel counts must be positive");
  return int(std::lround(48.0 * (n_full + 49) / (m + 49)));
}

}  // namespace st
