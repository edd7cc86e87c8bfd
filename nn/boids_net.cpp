// SPDX-License-Identifier: MIT
#include "nn/boids_net.h"

#include <stdexcept>

#include "nn/init.h"
#include "nn/linear.h"

namespace st {

BoidsNet::BoidsNet(const BoidsNetConfig& config) : config_(config) {
  const auto& c = config;
  if (c.input_channels <= 0 || c.first_width <= 0 || c.boids <= 0 || c.state <= 0 || c.hidden <= 0)
    throw std::invalid_argument("BoidsNet: sizes must be positive");
  if (!c.residual_channels.empty() && int(c.residual_channels.size()) != c.state)
    throw std::invalid_argument("BoidsNet: residual_channels must name one input channel per state value");
  for (int ch : c.residual_channels)
    if (ch < 0 || ch >= c.input_channels)
      throw std::invalid_argument("BoidsNet: residual channel " + std::to_string(ch) + " out of range");
  InitRng rng(c.seed);
  auto reduce = make_conv1d(c.input_channels, c.first_width, false, false, "reduce");
  xavier_uniform_init(*reduce, rng);
  net_.add(std::move(reduce));
  for (int i = 0; i < 3; ++i) {
    auto conv = make_conv1d(i == 0 ? c.first_width : 48, 48, true, true, "conv" + std::to_string(i + 1));
    identity_init(*conv);
    net_.add(std::move(conv));
  }
  int in = 48 * c.boids;
  for (int i = 0; i < 4; ++i) {
    const int out = i < 3 ? c.hidden : c.boids * c.state;
    auto fc = std::make_unique<Linear>(in, out, true, true, "fc" + std::to_string(i + 1));
    xavier_uniform_init(*fc, rng);
    net_.add(std::move(fc));
    in = out;
  }
}

Tensor BoidsNet::forward(const Tensor& x, bool training) {
  if (x.c() != config_.input_channels || x.h() != 1 || x.w() != config_.boids)
    throw std::invalid_argument("BoidsNet: expected input (B, " + std::to_string(config_.input_channels) + ", 1, " +
                                std::to_string(config_.boids) + "), got " + x.shape_string());
  Tensor y = net_.forward(x, training);
  if (!config_.residual_channels.empty())
    for (int n = 0; n < x.n(); ++n)
      for (int b = 0; b < config_.boids; ++b)
        for (int j = 0; j < config_.state; ++j)
          y.data()[size_t(n) * y.c() + b * config_.state + j] += x.at(n, config_.residual_channels[j], 0, b);
  return y;
}

// The residual path carries no parameters, so only the network's gradients are needed.
void BoidsNet::backward(const Tensor& grad_out) { net_.backward(grad_out, false); }

std::string BoidsNet::describe() const {
  const auto& c = config_;
  std::string residual;
  for (int ch : c.residual_channels) {
    if (!residual.empty()) residual += ':';
    residual += std::to_string(ch);
  }
  return "BoidsNet(N=" + std::to_string(c.input_channels) + ",K=" + std::to_string(c.first_width) +
         ",boids=" + std::to_string(c.boids) + ",state=" + std::to_string(c.state) +
         ",hidden=" + std::to_string(c.hidden) + ",residual=" + residual + ")";
}

}  // namespace st
