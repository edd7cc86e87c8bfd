#include "runtime/rng.h"

#include <cmath>
#include <numbers>

namespace st {

namespace {
// Constants of the Philox-4x32 reference: round multipliers and Weyl key increments.
constexpr uint32_t kMul0 = 0xD2511F53u, kMul1 = 0xCD9E8D57u;
constexpr uint32_t kWeyl0 = 0x9E3779B9u, kWeyl1 = 0xBB67AE85u;

inline void mulhilo(uint32_t a, uint32_t b, uint32_t& hi, uint32_t& lo) {
  const uint64_t p = uint64_t(a) * uint64_t(b);
  hi = uint32_t(p >> 32);
  lo = uint32_t(p);
}
}  // namespace

PhiloxCounter philox4x32(PhiloxCounter c, PhiloxKey k) {
  for (int round = 0; round < 10; ++round) {
    uint32_t hi0, lo0, hi1, lo1;
    mulhilo(kMul0, c[0], hi0, lo0);
    mulhilo(kMul1, c[2], hi1, lo1);
    c = {hi1 ^ c[1] ^ k[0], lo1, hi0 ^ c[3] ^ k[1], lo0};
    k[0] += kWeyl0;
    k[1] += kWeyl1;
  }
  return c;
}

PhiloxCounter sample_random_bits(uint64_t seed, int frame, uint64_t p, uint32_t sample) {
  return philox4x32({sample, uint32_t(p), uint32_t(p >> 32), static_cast<uint32_t>(frame)},
                    {uint32_t(seed), uint32_t(seed >> 32)});
}

NormalPair sample_jitter(uint64_t seed, int frame, uint64_t pixel, uint32_t sample) {
  const PhiloxCounter r = sample_random_bits(seed, frame, pixel, sample);
  // Box-Muller in double: both values are exactly N(0,1) up to rounding to float.
  const double radius = std::sqrt(-2.0 * std::log(uniform_open01(r[0])));
  const double angle = 2.0 * std::numbers::pi * uniform_open01(r[1]);
  return {static_cast<float>(radius * std::cos(angle)), static_cast<float>(radius * std::sin(angle))};
}

}  // namespace st
