// SPDX-License-Identifier: MIT
// The boids network of paper Appendix E / docs/REPRODUCTION.md §21. Input: per boid a feature
// vector, laid out as (B, N features, 1, boids); output (B, boids * 4 state, 1, 1), boid-major
// (boid b's state j at channel b*4 + j).
//   kernel-1 conv1d N -> K (no bias, Xavier), three kernel-1 conv1d -> 48 + leaky (identity),
//   flatten (48 * boids, channel-major), FC 256, 256, 256 and boids*4, each + leaky ReLU
//   (the reference applies it to the output layer too);
//   residual: output += input channels residual_channels[j] of boid b (the normalised coarse
//   simulation state), when residual_channels is non-empty.
#pragma once

#include <cstdint>
#include <vector>

#include "nn/layer.h"

namespace st {

struct BoidsNetConfig {
  int input_channels = 8;  // N: trace length, or 8 for the I/O baseline
  int first_width = 48;    // K (48 ours, 1173 baseline)
  int boids = 40;
  int state = 4;           // position and velocity in 2-D
  int hidden = 256;
  std::vector<int> residual_channels;  // `state` input channels holding the coarse output state
  uint64_t seed = 0;
};

class BoidsNet final : public Module {
 public:
  explicit BoidsNet(const BoidsNetConfig& config);
  Tensor forward(const Tensor& x, bool training = true);
  void backward(const Tensor& grad_out);
  std::vector<Parameter*> parameters() override { return net_.parameters(); }
  std::string describe() const override;

 private:
  BoidsNetConfig config_;
  Sequential net_;
};

}  // namespace st
