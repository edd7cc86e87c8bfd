#include "runtime/rng.h"

#include <cmath>
#include <cstring>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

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

#if defined(__AVX512F__)
// 16 pixels of sample_jitter_row at once, in AVX-512, with the scalar code's operations
// one for one (IEEE add, multiply, divide, sqrt and explicit fma round the same in either),
// so the values are bit-identical to sample_jitter's. GCC's own vectorisation of the
// scalar block loops left the jitter a large part of a cheap shader's render; this path is
// leaner, and one Philox per pixel pair (rng.h) halves the Philox part (bench_render_inputs
// prints the jitter's cost per frame). Divide and sqrt are the dear parts of the transform.

// The maskz forms with every lane set: the plain intrinsics pass GCC 12 an "undefined"
// operand that it then warns about (-Wmaybe-uninitialized).
inline __m512i mul_epu32(__m512i a, __m512i b) { return _mm512_maskz_mul_epu32(0xff, a, b); }
inline __m512i swap_halves(__m512i a) { return _mm512_maskz_shuffle_epi32(0xffff, a, _MM_PERM_CDAB); }
inline __m512i srli32(__m512i a, unsigned s) { return _mm512_maskz_srli_epi32(0xffff, a, s); }
inline __m512 to_float(__m512i a) { return _mm512_maskz_cvtepi32_ps(0xffff, a); }

// Philox rounds for 8 pixel pairs, one per 64-bit lane, each counter word in the lane's
// low half: vpmuludq reads only low halves, so a product's low word is in place and its
// high word is a swap of the two halves away, and the garbage the high halves pick up
// never reaches a result. The swap is a vpshufd, on another port than the multiplies
// (512-bit shifts would share theirs). The four words out, in their low halves.
inline void philox8(const uint32_t (&round_key0)[10], const uint32_t (&round_key1)[10], __m512i& c0, __m512i& c1,
                    __m512i& c2, __m512i& c3) {
  const __m512i mul0 = _mm512_set1_epi64(kMul0), mul1 = _mm512_set1_epi64(kMul1);
  for (int round = 0; round < 10; ++round) {
    const __m512i p0 = mul_epu32(c0, mul0), p1 = mul_epu32(c2, mul1);
    constexpr int kXor3 = 0x96;  // vpternlog truth table of x ^ y ^ z
    c0 = _mm512_ternarylogic_epi64(swap_halves(p1), c1, _mm512_set1_epi64(round_key0[round]), kXor3);
    c2 = _mm512_ternarylogic_epi64(swap_halves(p0), c3, _mm512_set1_epi64(round_key1[round]), kXor3);
    c1 = p1;
    c3 = p0;
  }
}

// 16 32-bit lanes: even lanes from the low halves of `even`, odd lanes from those of `odd`.
inline __m512i interleave_low_halves(__m512i even, __m512i odd) {
  return _mm512_mask_blend_epi32(0xAAAA, even, swap_halves(odd));
}

inline __m512 fma16(__m512 a, __m512 b, float c) { return _mm512_fmadd_ps(a, b, _mm512_set1_ps(c)); }

// log_unit on 16 lanes.
inline __m512 log_unit16(__m512 u) {
  const __m512i bits = _mm512_castps_si512(u);
  __m512i e = _mm512_sub_epi32(srli32(bits, 23), _mm512_set1_epi32(127));
  __m512 m = _mm512_castsi512_ps(_mm512_or_si512(_mm512_and_si512(bits, _mm512_set1_epi32(0x007fffff)),
                                                 _mm512_set1_epi32(0x3f800000)));
  const __mmask16 high = _mm512_cmp_ps_mask(m, _mm512_set1_ps(1.41421356f), _CMP_GT_OQ);
  m = _mm512_mask_mul_ps(m, high, m, _mm512_set1_ps(0.5f));
  e = _mm512_mask_add_epi32(e, high, e, _mm512_set1_epi32(1));
  const __m512 one = _mm512_set1_ps(1.0f);
  const __m512 s = _mm512_div_ps(_mm512_sub_ps(m, one), _mm512_add_ps(m, one)), s2 = _mm512_mul_ps(s, s);
  __m512 p = _mm512_set1_ps(1.0f / 11.0f);
  p = fma16(p, s2, 1.0f / 9.0f);
  p = fma16(p, s2, 1.0f / 7.0f);
  p = fma16(p, s2, 1.0f / 5.0f);
  p = fma16(p, s2, 1.0f / 3.0f);
  p = fma16(p, s2, 1.0f);
  const __m512 two_s_p = _mm512_mul_ps(_mm512_mul_ps(_mm512_set1_ps(2.0f), s), p);
  return _mm512_fmadd_ps(to_float(e), _mm512_set1_ps(0.693147180559945f), two_s_p);
}

// Pixels x .. x + 15 of row y, x even: the 8 pairs' Philox words 0, 1 are the even
// pixels' and words 2, 3 the odd pixels'.
void jitter16(const uint32_t (&round_key0)[10], const uint32_t (&round_key1)[10], uint32_t sample, int x, int y,
              int frame, float* n1, float* n2) {
  __m512i c0 = _mm512_set1_epi64(sample), c2 = _mm512_set1_epi64(uint32_t(y)),
          c3 = _mm512_set1_epi64(uint32_t(frame));
  __m512i c1 = _mm512_add_epi64(_mm512_set1_epi64(uint32_t(x >> 1)), _mm512_setr_epi64(0, 1, 2, 3, 4, 5, 6, 7));
  philox8(round_key0, round_key1, c0, c1, c2, c3);
  const __m512i a = interleave_low_halves(c0, c2), b = interleave_low_halves(c1, c3);
  // Radius: u1 = (a >> 9 + 1/2) 2^-23, r = sqrt(-2 ln u1).
  const __m512 u1 = _mm512_mul_ps(_mm512_add_ps(to_float(srli32(a, 9)), _mm512_set1_ps(0.5f)),
                                  _mm512_set1_ps(0x1p-23f));
  const __m512 radius = _mm512_maskz_sqrt_ps(0xffff, _mm512_mul_ps(_mm512_set1_ps(-2.0f), log_unit16(u1)));
  // Angle: quadrant q = b >> 30 and f of quarter_sincos.
  const __m512 f = _mm512_mul_ps(
      to_float(_mm512_and_si512(srli32(b, 8), _mm512_set1_epi32(0x3fffff))),
      _mm512_set1_ps(0x1p-22f));
  const __m512 t = _mm512_mul_ps(f, _mm512_set1_ps(1.57079632679489662f)), t2 = _mm512_mul_ps(t, t);
  __m512 ps = _mm512_set1_ps(-1.0f / 6227020800.0f);
  ps = fma16(ps, t2, 1.0f / 39916800.0f);
  ps = fma16(ps, t2, -1.0f / 362880.0f);
  ps = fma16(ps, t2, 1.0f / 5040.0f);
  ps = fma16(ps, t2, -1.0f / 120.0f);
  ps = fma16(ps, t2, 1.0f / 6.0f);
  const __m512i sign = _mm512_set1_epi32(int(0x80000000u));
  const __m512 neg_t = _mm512_castsi512_ps(_mm512_xor_si512(_mm512_castps_si512(t), sign));
  const __m512 s = _mm512_fmadd_ps(_mm512_mul_ps(neg_t, t2), ps, t);
  __m512 pc = _mm512_set1_ps(1.0f / 479001600.0f);
  pc = fma16(pc, t2, -1.0f / 3628800.0f);
  pc = fma16(pc, t2, 1.0f / 40320.0f);
  pc = fma16(pc, t2, -1.0f / 720.0f);
  pc = fma16(pc, t2, 1.0f / 24.0f);
  pc = fma16(pc, t2, -0.5f);
  const __m512 c = _mm512_fmadd_ps(t2, pc, _mm512_set1_ps(1.0f));
  // (cos, sin) by quadrant: (c, s), (-s, c), (-c, -s), (s, -c).
  const __m512i q = srli32(b, 30);
  const __mmask16 odd = _mm512_test_epi32_mask(q, _mm512_set1_epi32(1));
  const __mmask16 neg_cos = _mm512_cmp_epu32_mask(_mm512_sub_epi32(q, _mm512_set1_epi32(1)), _mm512_set1_epi32(2),
                                                  _MM_CMPINT_LT);  // q is 1 or 2
  const __mmask16 neg_sin = _mm512_cmp_epu32_mask(q, _mm512_set1_epi32(2), _MM_CMPINT_NLT);
  const __m512i cos_a = _mm512_mask_xor_epi32(_mm512_castps_si512(_mm512_mask_blend_ps(odd, c, s)), neg_cos,
                                              _mm512_castps_si512(_mm512_mask_blend_ps(odd, c, s)), sign);
  const __m512i sin_a = _mm512_mask_xor_epi32(_mm512_castps_si512(_mm512_mask_blend_ps(odd, s, c)), neg_sin,
                                              _mm512_castps_si512(_mm512_mask_blend_ps(odd, s, c)), sign);
  _mm512_storeu_ps(n1, _mm512_mul_ps(radius, _mm512_castsi512_ps(cos_a)));
  _mm512_storeu_ps(n2, _mm512_mul_ps(radius, _mm512_castsi512_ps(sin_a)));
}
#endif

}  // namespace

PhiloxCounter philox4x32(PhiloxCounter counter, PhiloxKey key) { return philox_rounds(counter, key); }

SampleBits sample_random_bits(uint64_t seed, int frame, uint64_t pixel, uint32_t sample) {
  const int x = static_cast<int>(uint32_t(pixel));
  const PhiloxCounter r =
      philox_rounds({sample, uint32_t(x >> 1), uint32_t(pixel >> 32), static_cast<uint32_t>(frame)}, seed_key(seed));
  return (x & 1) ? SampleBits{r[2], r[3]} : SampleBits{r[0], r[1]};
}

NormalPair sample_jitter(uint64_t seed, int frame, uint64_t pixel, uint32_t sample) {
  const SampleBits r = sample_random_bits(seed, frame, pixel, sample);
  return box_muller(r[0], r[1]);
}

void sample_jitter_row(uint64_t seed, int frame, int x0, int y, int count, uint32_t sample, float* n1, float* n2) {
  const PhiloxKey key = seed_key(seed);
#if defined(__AVX512F__)
  {
    uint32_t round_key0[10], round_key1[10];
    for (int round = 0; round < 10; ++round) {
      round_key0[round] = key[0] + uint32_t(round) * kWeyl0;
      round_key1[round] = key[1] + uint32_t(round) * kWeyl1;
    }
    if (count > 0 && (x0 & 1)) {  // the odd half of a pair first: the 16-lane groups start even
      const NormalPair j = sample_jitter(seed, frame, pixel_index(x0, y), sample);
      *n1++ = j.n1;
      *n2++ = j.n2;
      ++x0;
      --count;
    }
    int done = 0;
    for (; done + 16 <= count; done += 16)
      jitter16(round_key0, round_key1, sample, x0 + done, y, frame, n1 + done, n2 + done);
    x0 += done;
    count -= done;
    n1 += done;
    n2 += done;
  }
#endif
  // Blocks of plain scalar loops (no std::array state) so that GCC vectorises both the
  // Philox rounds and the Box-Muller transform; the arithmetic is that of sample_jitter.
  constexpr int kBlock = 256;
  uint32_t a[kBlock], b[kBlock];
  for (int start = 0; start < count; start += kBlock) {
    const int n = count - start < kBlock ? count - start : kBlock;
    for (int i = 0; i < n; ++i) {
      const int x = x0 + start + i;
      uint32_t c0 = sample, c1 = uint32_t(x >> 1), c2 = uint32_t(y), c3 = uint32_t(frame);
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
      a[i] = (x & 1) ? c2 : c0;
      b[i] = (x & 1) ? c3 : c1;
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
