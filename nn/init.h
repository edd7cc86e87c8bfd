// SPDX-License-Identifier: MIT
// Seeded weight initialisation. The generator is a fixed 64-bit PRNG (SplitMix64) turned into
// floats by bit manipulation, so results are identical on every platform and standard library.
#pragma once

#include <cstdint>

#include "nn/conv2d.h"
#include "nn/linear.h"

namespace st {

class InitRng {
 public:
  explicit InitRng(uint64_t seed) : state_(seed) {}
  uint64_t next_u64();
  /// Uniform in [0, 1), 24 random bits.
  float uniform();

 private:
  uint64_t state_;
};

/// Xavier/Glorot uniform: U(-a, a), a = sqrt(6/(fan_in + fan_out)), fan = channels * k * k.
/// Bias (if any) to 0.
void xavier_uniform_init(Conv2d& conv, InitRng& rng);
void xavier_uniform_init(Linear& linear, InitRng& rng);
/// The reference's "identity" init: all weights 0 except the centre tap from input channel i to
/// output channel i for i < min(in, out); bias 0. A stride-1 conv so initialised copies its
/// first min(in, out) channels (valid padding: the centre crop).
void identity_init(Conv2d& conv);
/// Feature-reduction init: zeros except weight 1 from input channel colour_inputs[i] to output i.
void passthrough_init(Conv2d& conv, const int* colour_inputs, int count);

}  // namespace st
