// SPDX-License-Identifier: MIT
#include "nn/discriminator.h"

#include <stdexcept>

#include "nn/activations.h"
#include "nn/batch_norm.h"
#include "nn/conv2d.h"
#include "nn/init.h"

namespace st {

PatchGanDiscriminator::PatchGanDiscriminator(const PatchGanConfig& config) : config_(config) {
  if (config.input_channels <= 0 || config.base_width <= 0)
    throw std::invalid_argument("PatchGAN: channel counts must be positive");
  InitRng rng(config.seed);
  const int widths[4] = {config.base_width, 2 * config.base_width, 4 * config.base_width, 1};
  const int strides[4] = {2, 2, 1, 1};
  int in = config.input_channels;
  for (int i = 0; i < 4; ++i) {
    Conv2dConfig c;
    c.in_channels = in;
    c.out_channels = widths[i];
    c.kernel = 4;
    c.stride = strides[i];
    const bool norm = i == 1 || i == 2;
    c.bias = !norm;                // batch norm's shift replaces the bias
    c.leaky_relu = i == 0;         // after norm for layers 2-3, none on the logits
    auto conv = std::make_unique<Conv2d>(c, std::string("d") + std::to_string(i + 1));
    xavier_uniform_init(*conv, rng);
    net_.add(std::move(conv));
    if (norm) {
      net_.add(std::make_unique<BatchNorm2d>(widths[i], std::string("d") + std::to_string(i + 1) + ".bn"));
      net_.add(std::make_unique<LeakyRelu>(0.2f));
    }
    in = widths[i];
  }
}

Tensor PatchGanDiscriminator::forward(const Tensor& x, bool training) { return net_.forward(x, training); }

Tensor PatchGanDiscriminator::backward(const Tensor& grad_logits) { return net_.backward(grad_logits, true); }

std::string PatchGanDiscriminator::describe() const {
  return "PatchGAN(in=" + std::to_string(config_.input_channels) + ",ndf=" + std::to_string(config_.base_width) + ")";
}

}  // namespace st
