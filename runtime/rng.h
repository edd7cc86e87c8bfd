// Counter-based random numbers: any sample's jitter is a pure function of its key, so a
// sample can be reproduced alone and results never depend on threads or tile order.
//
// Philox-4x32-10 (Salmon et al., "Parallel random numbers: as easy as 1, 2, 3", SC'11):
// a 64-bit key (the seed) and a 128-bit counter (sample index, pixel pair, frame). A sample
// needs two 32-bit words and Philox gives four, so the two pixels (2i, y) and (2i + 1, y)
// share one counter: the even pixel takes words 0 and 1, the odd one words 2 and 3. That
// halves the Philox work of a row, the larger part of its jitter (bench_render_inputs),
// and any sample is still reproducible alone.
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

// The two 32-bit words of one sample of pixel (x, y): Philox under key = seed of the
// counter (sample, x >> 1, y, frame), words 0 and 1 for even x and 2 and 3 for odd x
// (x >> 1 is arithmetic: pixels -2 and -1 are a pair, and pairs are consecutive).
using SampleBits = std::array<uint32_t, 2>;
SampleBits sample_random_bits(uint64_t seed, int frame, uint64_t pixel, uint32_t sample);

// Two independent standard normal values: Box-Muller on the sample's two words, in float,
// with the library-free log and sin/cos of rng.cpp (relative error below 1e-6), so the
// values are the same on every machine and the row version vectorises.
struct NormalPair {
  float n1, n2;
};
NormalPair sample_jitter(uint64_t seed, int frame, uint64_t pixel, uint32_t sample);

// sample_jitter for pixels (x0 + i, y), i in [0, count), into n1[i], n2[i]; bit-identical
// to calling sample_jitter per pixel.
void sample_jitter_row(uint64_t seed, int frame, int x0, int y, int count, uint32_t sample, float* n1, float* n2);

}  // namespace st
