// Seeds of the simulation experiments: every random choice (a split's data, a step's batch) is
// keyed by the run's seed and what it is for, so that a resumed run draws what an uninterrupted
// one would.
#pragma once

#include <cstdint>

namespace st {

// A seed for one use of `seed`: SplitMix64's finaliser of the three mixed together.
inline uint64_t derive_simulation_seed(uint64_t seed, uint64_t a, uint64_t b = 0) {
  uint64_t z = seed ^ (a * 0x9E3779B97F4A7C15ull) ^ (b * 0xC2B2AE3D27D4EB4Full);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace st
