// Counter-based random numbers: any sample's jitter is a pure function of its key, so a
// sample can be reproduced alone and results never depend on threads or tile order.
//
// Philox-4x32-10 (Salmon et al., "Parallel random numbers: as easy as 1, 2, 3", SC'11):
// a 64-bit key (the seed) and a 128-bit counter (frame, pixel index, sample index).
#pragma once

#include <array>
#include <cstdint>

namespace st {

using PhiloxCounter = std::array<uint32_t, 4>;
using PhiloxKey = std::array<uint32_t, 2>;

// Ten rounds of Philox-4x32 on `counter` under `key`.
PhiloxCounter philox4x32(PhiloxCounter counter, PhiloxKey key);

// The pixel index of image pixel (x, y): the two signed 32-bit coordinates side by side, so
// every pixel of every possible window (margins give negative or out-of-image coordinates)
// has its own key, and a sample never depends on the window it was rendered in.
inline uint64_t pixel_index(int x, int y) { return uint64_t(uint32_t(y)) << 32 | uint32_t(x); }

// The four 32-bit words for one sample: counter (sample, pixel low, pixel high, frame),
// key = seed.
PhiloxCounter sample_random_bits(uint64_t seed, int frame, uint64_t pixel, uint32_t sample);

// A uniform double in the open interval (0, 1) from 32 bits (never 0, so log() is safe).
inline double uniform_open01(uint32_t bits) { return (double(bits) + 0.5) * (1.0 / 4294967296.0); }

// Two independent standard normal values (Box-Muller on the first two words).
struct NormalPair {
  float n1, n2;
};
NormalPair sample_jitter(uint64_t seed, int frame, uint64_t pixel, uint32_t sample);

}  // namespace st
