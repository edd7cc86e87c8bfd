#include "runtime/rng.h"

#include <cmath>
#include <cstring>

#include "runtime/vmath.h"

namespace st {

namespace {
// Constants of the Philox-4x32 reference: round multipliers and Weyl key increments.
constexpr uint32_t kMul0 = 0xD2511F53u, kMul1 = 0xCD9E8D57u;
constexpr uint32_t kWeyl0 = 0x9E3779B9u, kWeyl1 = 0xBB67AE85u;

inline PhiloxCounter philox_rounds(PhiloxCounter c, PhiloxKey k) {
  for (int round = 0; round < 10; ++round) {
    const uint64_t p0 = uint64_t(kMul0) * c[0], p1 = uint64_t(kMul1) * c[2];
    c = {uint32_t(p1 >> 32) ^ c[1] ^ k[0], uint32_t(p1), uint32_t(p0 >> 32) ^ c[3] ^ k[1], uint32_t(p0)};
    k[0] += kWeyl0;
    k[1] += kWeyl1;
  }
  return c;
}

// Natural log of u in (0, 1]: u = m 2^e with m in [sqrt(1/2), sqrt(2)), ln m through the
// atanh series in s = (m - 1) / (m + 1), |s| < 0.172, to s^11 (truncation < 1e-9).
// Written without library calls or branches so the row loop vectorises, and with every
// multiply-add an explicit fma so the scalar and vector code round identically.
inline float log_unit(float u) {
  uint32_t bits;
  std::memcpy(&bits, &u, 4);
  int e = int(bits >> 23) - 127;
  bits = (bits & 0x007fffffu) | 0x3f800000u;  // m in [1, 2)
  float m;
  std::memcpy(&m, &bits, 4);
  const bool high = m > 1.41421356f;
  m = high ? 0.5f * m : m;
  e = high ? e + 1 : e;
  const float s = (m - 1.0f) / (m + 1.0f), s2 = s * s;
  float p = 1.0f / 11.0f;
  p = std::fma(p, s2, 1.0f / 9.0f);
  p = std::fma(p, s2, 1.0f / 7.0f);
  p = std::fma(p, s2, 1.0f / 5.0f);
  p = std::fma(p, s2, 1.0f / 3.0f);
  p = std::fma(p, s2, 1.0f);
  return std::fma(float(e), 0.693147180559945f, 2.0f * s * p);
}

// sin and cos of (pi/2) f for f in [0, 1): Taylor polynomials to degree 13/12 (truncation
// below 7e-10 on [0, pi/2]).
inline void quarter_sincos(float f, float& s, float& c) {
  const float t = f * 1.57079632679489662f, t2 = t * t;
  float ps = -1.0f / 6227020800.0f;
  ps = std::fma(ps, t2, 1.0f / 39916800.0f);
  ps = std::fma(ps, t2, -1.0f / 362880.0f);
  ps = std::fma(ps, t2, 1.0f / 5040.0f);
  ps = std::fma(ps, t2, -1.0f / 120.0f);
  ps = std::fma(ps, t2, 1.0f / 6.0f);
  s = std::fma(-t * t2, ps, t);
  float pc = 1.0f / 479001600.0f;
  pc = std::fma(pc, t2, -1.0f / 3628800.0f);
  pc = std::fma(pc, t2, 1.0f / 40320.0f);
  pc = std::fma(pc, t2, -1.0f / 720.0f);
  pc = std::fma(pc, t2, 1.0f / 24.0f);
  pc = std::fma(pc, t2, -0.5f);
  c = std::fma(t2, pc, 1.0f);
}

// Box-Muller in two steps, radius^2 then the pair, so that the row loop can take the
// square roots out: a loop calling std::sqrt does not vectorise (sqrt may set errno).
// u1 = (23 bits + 1/2) / 2^23, exact in float, in (0, 1), so |n| <= sqrt(-2 ln 2^-24) = 5.8.
inline float box_muller_radius2(uint32_t a) {
  const float u1 = (float(a >> 9) + 0.5f) * 0x1p-23f;
  return -2.0f * log_unit(u1);
}

inline NormalPair box_muller_from(float radius, uint32_t b) {
  // u2 = 24 bits / 2^24 in [0, 1); angle 2 pi u2 = quadrant q (top two bits) + (pi/2) f.
  const uint32_t q = b >> 30;
  const float f = float((b >> 8) & 0x3fffffu) * 0x1p-22f;
  float s, c;
  quarter_sincos(f, s, c);
  const float cos_a = q == 0 ? c : q == 1 ? -s : q == 2 ? -c : s;
  const float sin_a = q == 0 ? s : q == 1 ? c : q == 2 ? -s : -c;
  return {radius * cos_a, radius * sin_a};
}

inline NormalPair box_muller(uint32_t a, uint32_t b) {
  return box_muller_from(std::sqrt(box_muller_radius2(a)), b);
}

inline PhiloxKey seed_key(uint64_t seed) { return {uint32_t(seed), uint32_t(seed >> 32)}; }

}  // namespace

PhiloxCounter philox4x32(PhiloxCounter counter, PhiloxKey key) { return philox_rounds(counter, key); }

PhiloxCounter sample_random_bits(uint64_t seed, int frame, uint64_t p, uint32_t sample) {
  return philox_rounds({sample, uint32_t(p), uint32_t(p >> 32), static_cast<uint32_t>(frame)}, seed_key(seed));
}

NormalPair sample_jitter(uint64_t seed, int frame, uint64_t pixel, uint32_t sample) {
  const PhiloxCounter r = sample_random_bits(seed, frame, pixel, sample);
  return box_muller(r[0], r[1]);
}

void sample_jitter_row(uint64_t seed, int frame, int x0, int y, int count, uint32_t sample, float* n1, float* n2) {
  const PhiloxKey key = seed_key(seed);
  // Blocks of plain scalar loops (no std::array state) so that GCC vectorises both the
  // Philox rounds and the Box-Muller transform; the arithmetic is that of sample_jitter.
  constexpr int kBlock = 256;
  uint32_t a[kBlock], b[kBlock];
  for (int start = 0; start < count; start += kBlock) {
    const int n = count - start < kBlock ? count - start : kBlock;
    for (int i = 0; i < n; ++i) {
      uint32_t c0 = sample, c1 = uint32_t(x0 + start + i), c2 = uint32_t(y), c3 = uint32_t(frame);
      uint32_t k0 = key[0], k1 = key[1];
      for (int round = 0; round < 10; ++round) {
        const uint64_t p0 = uint64_t(kMul0) * c0, p1 = uint64_t(kMul1) * c2;
        const uint32_t next0 = uint32_t(p1 >> 32) ^ c1 ^ k0, next2 = uint32_t(p0 >> 32) ^ c3 ^ k1;
        c1 = uint32_t(p1);
        c3 = uint32_t(p0);
        c0 = next0;
        c2 = next2;
        k0 += kWeyl0;
        k1 += kWeyl1;
      }
      a[i] = c0;
      b[i] = c1;
    }
    float radius[kBlock];
    for (int i = 0; i < n; ++i) radius[i] = box_muller_radius2(a[i]);
    vm::sqrt(radius, radius, size_t(n));  // IEEE sqrt, as std::sqrt in box_muller
    for (int i = 0; i < n; ++i) {
      const NormalPair j = box_muller_from(radius[i], b[i]);
      n1[start + i] = j.n1;
      n2[start + i] = j.n2;
    }
  }
}

}  // namespace st
