// SPDX-License-Identifier: MIT
#include "nn/init.h"

#include <cmath>
#include <stdexcept>

namespace st {

uint64_t InitRng::next_u64() {
  uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

float InitRng::uniform() { return float(next_u64() >> 40) * (1.0f / 16777216.0f); }

namespace {
void fill_uniform(Tensor& t, float limit, InitRng& rng) {
  for (size_t i = 0; i < t.size(); ++i) t.data()[i] = (2.0f * rng.uniform() - 1.0f) * limit;
}
}  // namespace

void xavier_uniform_init(Conv2d& conv, InitRng& rng) {
  const auto& c = conv.config();
  const double area = double(c.kernel) * c.kernel;
  fill_uniform(conv.weight().value, float(std::sqrt(6.0 / (area * (c.in_channels + c.out_channels)))), rng);
  if (conv.bias()) conv.bias()->value.zero();
}

void xavier_uniform_init(Linear& linear, InitRng& rng) {
  Tensor& w = linear.weight().value;
  fill_uniform(w, float(std::sqrt(6.0 / (double(w.n()) + w.c()))), rng);
  if (linear.bias()) linear.bias()->value.zero();
}

void identity_init(Conv2d& conv) {
  const auto& c = conv.config();
  Tensor& w = conv.weight().value;
  w.zero();
  const int centre = c.kernel / 2;
  for (int i = 0; i < std::min(c.in_channels, c.out_channels); ++i) w.at(i, i, centre, centre) = 1.0f;
  if (conv.bias()) conv.bias()->value.zero();
}

void passthrough_init(Conv2d& conv, const int* colour_inputs, int count) {
  const auto& c = conv.config();
  Tensor& w = conv.weight().value;
  w.zero();
  const int centre = c.kernel / 2;
  for (int i = 0; i < count && i < c.out_channels; ++i) {
    if (colour_inputs[i] < 0 || colour_inputs[i] >= c.in_channels)
      throw std::invalid_argument("passthrough init: colour input " + std::to_string(colour_inputs[i]) +
                                  " is not one of the " + std::to_string(c.in_channels) + " input channels");
    w.at(i, colour_inputs[i], centre, centre) = 1.0f;
  }
  if (conv.bias()) conv.bias()->value.zero();
}

}  // namespace st
