#include "runtime/vmath.h"

#include <algorithm>
#include <cstdint>
#include <cstring>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

// GCC vector extensions are the one thin SIMD layer: 8 lanes, evaluated in double.
// Passing them by value between always-inlined helpers is fine; silence the ABI note
// GCC prints when the build is not AVX-512.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace st::vm {
namespace {

typedef double V8d __attribute__((vector_size(64)));
typedef int64_t V8l __attribute__((vector_size(64)));
typedef float V8f __attribute__((vector_size(32)));
typedef int32_t V8i __attribute__((vector_size(32)));

#define ST_INLINE static inline __attribute__((always_inline))

ST_INLINE V8d splat(double v) { return V8d{} + v; }
ST_INLINE V8d vsel(V8l m, V8d a, V8d b) { return m ? a : b; }
ST_INLINE V8d vfma(V8d a, V8d b, V8d c) {
#if defined(__AVX512F__)
  return (V8d)_mm512_fmadd_pd((__m512d)a, (__m512d)b, (__m512d)c);
#else
  V8d r;
  for (int i = 0; i < 8; ++i) r[i] = std::fma(a[i], b[i], c[i]);
  return r;
#endif
}
ST_INLINE V8d vsqrt(V8d x) {
#if defined(__AVX512F__)
  return (V8d)_mm512_maskz_sqrt_pd(0xff, (__m512d)x);  // maskz: no "undefined" source operand
#else
  V8d r;
  for (int i = 0; i < 8; ++i) r[i] = std::sqrt(x[i]);
  return r;
#endif
}
ST_INLINE V8d vabs(V8d x) { return (V8d)((V8l)x & 0x7fffffffffffffffLL); }
ST_INLINE V8d vcopysign(V8d mag, V8d sign) {
  return (V8d)(((V8l)mag & 0x7fffffffffffffffLL) | ((V8l)sign & (int64_t)0x8000000000000000ULL));
}
ST_INLINE V8d vmin(V8d a, double b) { return vsel(a > b, splat(b), a); }  // NaN stays NaN
// Round to nearest integer for |x| < 2^51 (exact under round-to-nearest).
ST_INLINE V8d vrint(V8d x) { return (x + 0x1.8p52) - 0x1.8p52; }
ST_INLINE V8d pow2i(V8d k) {  // 2^k for integral k in the normal double range
  V8l ki = __builtin_convertvector(k, V8l);
  return (V8d)((ki + 1023) << 52);
}

// Horner evaluation of sum c[i] * u^i.
template <size_t N>
ST_INLINE V8d horner(V8d u, const double (&c)[N]) {
  V8d p = splat(c[N - 1]);
  for (size_t i = N - 1; i-- > 0;) p = vfma(p, u, splat(c[i]));
  return p;
}

// Series coefficients are exact rationals rounded once to double.
constexpr double inv_factorial(int n) {
  double f = 1;
  for (int i = 2; i <= n; ++i) f *= i;
  return 1.0 / f;
}
template <size_t N, class F>
constexpr auto make_table(F f) {
  struct T { double c[N]; } t{};
  for (size_t i = 0; i < N; ++i) t.c[i] = f(static_cast<int>(i));
  return t;
}
// For tan: sin r = r (1 + sum_k (-1)^k r^2k / (2k+1)!), k <= 5, and cos r = sum_k (-1)^k
// r^2k / (2k)!, k <= 6: the first omitted terms are < 7e-12 and < 4e-13 for |r| <= pi/4.
constexpr auto kSin = make_table<6>([](int k) { return (k % 2 ? -1.0 : 1.0) * inv_factorial(2 * k + 1); });
constexpr auto kCos = make_table<7>([](int k) { return (k % 2 ? -1.0 : 1.0) * inv_factorial(2 * k); });
// For sin and cos: the same odd series to k <= 7 over |r| <= pi/2, where the first omitted
// term is < 6.1e-12 (relative: sin r >= 2r/pi there), below 2^-13 ulp of the float result.
// That is all near_tie needs (a margin of 0.009 ulp over glibc's own error, see there);
// more terms would only cost time.
constexpr auto kSinHalfTurn = make_table<8>([](int k) { return (k % 2 ? -1.0 : 1.0) * inv_factorial(2 * k + 1); });
// e^r = sum r^n / n!, n <= 10: truncation < 2.3e-13 relative for |r| <= ln2/2, below
// 2^-18 ulp of a float (the float result is the correctly rounded one in practice).
constexpr auto kExp = make_table<11>([](int n) { return inv_factorial(n); });
// atanh s = s sum s^2k / (2k+1), k <= 14: truncation < 1e-18 for |s| <= 0.25.
constexpr auto kAtanh = make_table<15>([](int k) { return 1.0 / (2 * k + 1); });
constexpr auto kAtanhMantissa = make_table<9>([](int k) { return 1.0 / (2 * k + 1); });
// atan t = t sum (-1)^k t^2k / (2k+1), k <= 10: truncation < 1.2e-14 relative for
// |t| <= tan(pi/12) (2^-22 ulp of a float).
constexpr auto kAtan = make_table<11>([](int k) { return (k % 2 ? -1.0 : 1.0) / (2 * k + 1); });
// sinh a = a sum a^2k / (2k+1)!, k <= 8, used for |a| < 0.5.
constexpr auto kSinh = make_table<9>([](int k) { return inv_factorial(2 * k + 1); });

constexpr double kPi = 3.141592653589793238;
constexpr double kPi2 = 1.570796326794896619;
constexpr double kPi6 = 0.523598775598298873;
constexpr double kTanPi12 = 0.267949192431122706;
constexpr double kSqrt3 = 1.732050807568877294;
constexpr double kSqrt2 = 1.414213562373095049;
constexpr double kTwoOverPi = 0.636619772367581343;
constexpr double kLog2e = 1.442695040888963407;
constexpr double kLn2 = 0.693147180559945309;
// pi/2 = kPio2hi + kPio2lo + O(2^-107). For a float |x| < 2^20 and the integer k nearest
// to x * 2/pi, x - k * kPio2hi is exact in one fma: when k != 0 both terms are multiples
// of 2^-52 and the difference is below 1 in magnitude. The second fma adds the low part
// with one rounding; the neglected rest is below 2^-87 absolute.
constexpr double kPio2hi = 0x1.921fb54442d18p+0;
constexpr double kPio2lo = 0x1.1a62633145c07p-54;
// pi = kPiHi + kPiLo, likewise: for x = k pi + r, x - k * kPiHi is exact (multiples of
// 2^-51 below 2 in magnitude), and x - m * kPio2hi for odd m too (multiples of 2^-52;
// for k = 0 and tiny x the result is near -pi/2, where one rounding is harmless).
constexpr double kPiHi = 0x1.921fb54442d18p+1;
constexpr double kPiLo = 0x1.1a62633145c07p-53;
constexpr double kInvPi = 0x1.45f306dc9c883p-2;
// ln 2 = kLn2hi + kLn2lo; kLn2hi has 40 bits so k * kLn2hi is exact for |k| < 2^13.
constexpr double kLn2hi = 0x1.62e42fefa2000p-1;
constexpr double kLn2lo = 0x1.9ef35793c7673p-41;

// --- double-precision cores ---------------------------------------------------------

struct SinCos {
  V8d s, c;    // sin and cos of the reduced argument
  V8l q;       // quadrant
};
ST_INLINE SinCos sincos_reduced(V8d x) {  // |x| < 2^20
  V8d k = vrint(x * kTwoOverPi);
  V8d r = vfma(-k, splat(kPio2hi), x);
  r = vfma(-k, splat(kPio2lo), r);
  V8d r2 = r * r;
  SinCos out;
  out.s = r * horner(r2, kSin.c);
  out.c = horner(r2, kCos.c);
  out.q = __builtin_convertvector(k, V8l) & 3;
  return out;
}

// sin x = (-1)^k sin r for x = k pi + r, and cos x = (-1)^(k+1) sin r for
// x = (k + 1/2) pi + r, |r| <= pi/2 (|x| < 2^20): one series per lane, and the sign folded
// into r (sin is odd) instead of selects between a sine and a cosine series.
ST_INLINE V8d signed_sin_series(V8d r, V8l flip) {  // flip: sign bit set to negate
  r = (V8d)((V8l)r ^ (flip & (int64_t)0x8000000000000000ULL));
  return r * horner(r * r, kSinHalfTurn.c);
}
ST_INLINE V8d sin_core(V8d x) {
  const V8d k = vrint(x * kInvPi);
  V8d r = vfma(-k, splat(kPiHi), x);
  r = vfma(-k, splat(kPiLo), r);
  return signed_sin_series(r, __builtin_convertvector(k, V8l) << 63);
}
ST_INLINE V8d cos_core(V8d x) {
  const V8d k = vrint(x * kInvPi - 0.5);
  const V8d m = 2.0 * k + 1.0;  // exact
  V8d r = vfma(-m, splat(kPio2hi), x);
  r = vfma(-m, splat(kPio2lo), r);
  return signed_sin_series(r, (__builtin_convertvector(k, V8l) + 1) << 63);
}

// e^z for |z| <= 300 (caller clamps); NaN propagates.
ST_INLINE V8d exp_core(V8d z) {
  V8d k = vrint(z * kLog2e);
  V8d r = vfma(-k, splat(kLn2hi), z);
  r = vfma(-k, splat(kLn2lo), r);
  V8d p = horner(r, kExp.c);
  return p * pow2i(vsel(k == k, k, splat(0.0)));
}

ST_INLINE V8d atanh_series(V8d s) { return s * horner(s * s, kAtanh.c); }
// The same for |s| <= 3 - 2 sqrt2 = 0.172 (log of a mantissa in [sqrt2/2, sqrt2]), k <= 8:
// truncation < 1e-15 relative, 2^-26 ulp of a float.
ST_INLINE V8d atanh_series_mantissa(V8d s) { return s * horner(s * s, kAtanhMantissa.c); }

// Natural log of a positive finite normal double, split as e * ln2 + log(m).
struct LogParts {
  V8d e, log_m;
};
ST_INLINE LogParts log_parts(V8d y) {
  V8l bits = (V8l)y;
  V8l e = ((bits >> 52) & 0x7ff) - 1023;
  V8d m = (V8d)((bits & 0x000fffffffffffffLL) | 0x3ff0000000000000LL);  // [1, 2)
  V8l big = m > kSqrt2;
  m = vsel(big, m * 0.5, m);
  e = e - big;  // big is -1 where true
  V8d s = (m - 1.0) / (m + 1.0);
  return {__builtin_convertvector(e, V8d), 2.0 * atanh_series_mantissa(s)};
}
ST_INLINE V8d log_core(V8d y) {
  LogParts p = log_parts(y);
  return vfma(p.e, splat(kLn2hi), vfma(p.e, splat(kLn2lo), p.log_m));
}
// log(1 + u) for 0 <= u <= 0.66.
ST_INLINE V8d log1p_small(V8d u) { return 2.0 * atanh_series(u / (2.0 + u)); }

// atan of a >= 0 (or NaN); a = +inf gives pi/2.
ST_INLINE V8d atan_core(V8d a) {
  V8l inv = a > 1.0;
  V8d t = vsel(inv, 1.0 / a, a);
  V8l shift = t > kTanPi12;
  t = vsel(shift, (t * kSqrt3 - 1.0) / (t + kSqrt3), t);
  V8d r = t * horner(t * t, kAtan.c);
  r = vsel(shift, r + kPi6, r);
  return vsel(inv, kPi2 - r, r);
}

ST_INLINE V8d sinh_small(V8d a) { return a * horner(a * a, kSinh.c); }

// --- drivers ------------------------------------------------------------------------

ST_INLINE V8d widen(V8f x) {
#if defined(__AVX512F__)
  // One instruction (GCC splits the generic form in two halves); maskz: no "undefined"
  // source operand, which GCC 12 warns about.
  return (V8d)_mm512_maskz_cvtps_pd(0xff, (__m256)x);
#else
  return __builtin_convertvector(x, V8d);
#endif
}
ST_INLINE V8f narrow(V8d x) { return __builtin_convertvector(x, V8f); }
ST_INLINE bool any(V8i m) {
  uint64_t w[4];
  std::memcpy(w, &m, sizeof w);
  return (w[0] | w[1] | w[2] | w[3]) != 0;
}

ST_INLINE bool same_lanes(V8i a, V8i b) {
#if defined(__AVX512F__) && defined(__AVX512VL__)
  return _mm256_cmpeq_epi32_mask((__m256i)a, (__m256i)b) == 0xff;
#else
  return !any(a != b);
#endif
}

// out[i] = fast(x) lane-wise; lanes where `special` is set are recomputed with `libm`.
template <class Fast, class Special, class Libm>
ST_INLINE void map1(const float* x, float* out, size_t n, Fast fast, Special special, Libm libm) {
  auto block = [&](const float* src, float* dst) {
    V8f xf;
    std::memcpy(&xf, src, sizeof xf);
    V8f r = fast(xf);
    V8i sp = special(xf);
    if (any(sp)) [[unlikely]] {
      for (int k = 0; k < 8; ++k)
        if (sp[k]) r[k] = libm(xf[k]);
    }
    std::memcpy(dst, &r, sizeof r);
  };
  size_t i = 0;
  for (; i + 8 <= n; i += 8) block(x + i, out + i);
  if (i < n) {
    float in[8] = {}, res[8];
    std::memcpy(in, x + i, (n - i) * sizeof(float));
    block(in, res);
    std::memcpy(out + i, res, (n - i) * sizeof(float));
  }
}

// As map1, for kernels that also flag lanes to recompute with libm after the fact.
// Flagged lanes are frequent (sin/cos: about 1 in 7, see near_tie), so they are not
// handled block by block (a hard-to-predict branch per lane): their indices and inputs
// are collected without branches over a segment, then recomputed in one tight loop.
// The inputs are kept because `out` may be `x`.
struct Checked {
  V8f r;
  uint32_t redo;  // bit k: lane k is recomputed
};
template <class Fast, class Libm>
ST_INLINE void map1_checked(const float* x, float* out, size_t n, Fast fast, Libm libm) {
  constexpr size_t kSegment = 256;
  uint32_t redo_at[kSegment + 8];  // + 8: a block's append writes 8 lanes
  float redo_x[kSegment + 8];
  size_t count = 0;
  // A block whose 8 arguments are all, bit for bit, the previous block's last argument
  // gets that lane's value and flag: sine hashes take one argument per lattice cell, so
  // blocks inside a cell wider than 8 lanes repeat (fbm's coarse octaves: most blocks).
  // A flagged lane's value is fixed by flush() as any other.
  V8i last_bits{};
  Checked last{};
  bool have_last = false;
  auto block = [&](const float* src, float* dst, uint32_t first) {
    V8f xf;
    std::memcpy(&xf, src, sizeof xf);
    const V8i bits = (V8i)xf;
    Checked c;
    if (have_last && same_lanes(bits, V8i{} + last_bits[7])) {
      // Broadcast as integers: 0.0f + x would turn -0 into +0.
      c = Checked{(V8f)(V8i{} + ((V8i)last.r)[7]), (last.redo >> 7 & 1) ? 0xffu : 0u};
    } else {
      c = fast(xf);
      last_bits = bits;
      have_last = true;
    }
    last = c;
#if defined(__AVX512F__) && defined(__AVX512VL__)
    // Append of the flagged lanes without branches: compress them to the front.
    const __mmask8 m = __mmask8(c.redo);
    const __m256i at = _mm256_add_epi32(_mm256_set1_epi32(int(first)), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(redo_at + count), _mm256_maskz_compress_epi32(m, at));
    _mm256_storeu_ps(redo_x + count, _mm256_maskz_compress_ps(m, (__m256)xf));
    count += size_t(__builtin_popcount(m));
#else
    for (int k = 0; k < 8; ++k) {  // branch-free append of the flagged lanes
      redo_at[count] = first + uint32_t(k);
      redo_x[count] = xf[k];
      count += (c.redo >> k) & 1;
    }
#endif
    std::memcpy(dst, &c.r, sizeof c.r);
  };
  // Neighbouring lanes often share the argument (a sine hash of a lattice cell is the same
  // for every pixel of the cell), so a repeat of the previous flagged argument reuses its
  // result: the same input, the same glibc output.
  auto flush = [&](float* base) {
    uint32_t last_bits = 0;
    float last = 0;
    bool have_last = false;
    for (size_t j = 0; j < count; ++j) {
      uint32_t bits;
      std::memcpy(&bits, &redo_x[j], sizeof bits);
      if (!have_last || bits != last_bits) {
        last = libm(redo_x[j]);
        last_bits = bits;
        have_last = true;
      }
      base[redo_at[j]] = last;
    }
    count = 0;
  };
  size_t i = 0;
  while (i + 8 <= n) {
    const size_t end = std::min(n, i + kSegment) & ~size_t(7);
    for (size_t j = i; j < end; j += 8) block(x + j, out + j, uint32_t(j - i));
    flush(out + i);
    i = end;
  }
  if (i < n) {
    float in[8] = {}, res[8];
    std::memcpy(in, x + i, (n - i) * sizeof(float));
    block(in, res, 0);
    flush(res);
    std::memcpy(out + i, res, (n - i) * sizeof(float));
  }
}

// Lanes whose double-precision value v lies within kTieBand ulp of the midpoint
// between two floats. There glibc's sinf/cosf may round the other way than the
// correctly rounded result; everywhere else both give the same float. Recomputing these
// lanes with the C library makes sin and cos bit-equal to glibc, which matters for
// fract(sin(x) * 43758.5453) hashes, where any last-bit difference becomes visible (and
// for agreement with Mesa: llvmpipe shares glibc's roundings of near-ties more often than
// the correctly rounded ones; fbm_warp's conformance falls below softpipe's without this).
// The band: glibc 2.36 misrounds sinf/cosf only within 0.0607 ulp of a tie (every float
// below 2^20 checked offline), and v is within 2^-12 ulp of exact, so 0.07 has margin.
// The test works on v's bits: for a normal float result the 29 significand bits of the
// double below float precision place v between two floats, 2^28 being the midpoint; also
// across a power of two (rounding up into the next binade is an ordinary carry). Float
// denormal results round elsewhere and are rare: they are flagged.
constexpr double kTieBand = 0.07;
// Lane bits (bit k: lane k) straight from the compares, as AVX-512 mask registers.
ST_INLINE uint32_t near_tie(V8d v) {
  constexpr int64_t kHalf = int64_t(1) << 28, kBand = int64_t(kTieBand * 0x1p29);
  const V8l d = ((V8l)v & ((int64_t(1) << 29) - 1)) - kHalf;
  const V8d a = vabs(v);
#if defined(__AVX512F__)
  const __m512i di = (__m512i)d;
  const __mmask8 tie = _mm512_cmplt_epi64_mask(di, _mm512_set1_epi64(kBand)) &
                       _mm512_cmpgt_epi64_mask(di, _mm512_set1_epi64(-kBand));
  const __mmask8 denormal = _mm512_cmp_pd_mask((__m512d)a, _mm512_set1_pd(0x1p-126), _CMP_LT_OQ) &
                            _mm512_cmp_pd_mask((__m512d)a, _mm512_setzero_pd(), _CMP_NEQ_OQ);
  return uint32_t(tie | denormal);
#else
  const V8l flagged = ((d < kBand) & (d > -kBand)) | ((a < 0x1p-126) & (a != 0.0));
  uint32_t bits = 0;
  for (int k = 0; k < 8; ++k) bits |= uint32_t(flagged[k] != 0) << k;
  return bits;
#endif
}

template <class Fast, class Special, class Libm>
ST_INLINE void map2(const float* a, const float* b, float* out, size_t n, Fast fast, Special special,
                    Libm libm) {
  auto block = [&](const float* sa, const float* sb, float* dst) {
    V8f af, bf;
    std::memcpy(&af, sa, sizeof af);
    std::memcpy(&bf, sb, sizeof bf);
    V8f r = fast(af, bf);
    V8i sp = special(af, bf);
    if (any(sp)) [[unlikely]] {
      for (int k = 0; k < 8; ++k)
        if (sp[k]) r[k] = libm(af[k], bf[k]);
    }
    std::memcpy(dst, &r, sizeof r);
  };
  size_t i = 0;
  for (; i + 8 <= n; i += 8) block(a + i, b + i, out + i);
  if (i < n) {
    float ia[8] = {}, ib[8] = {}, res[8];
    std::memcpy(ia, a + i, (n - i) * sizeof(float));
    std::memcpy(ib, b + i, (n - i) * sizeof(float));
    block(ia, ib, res);
    std::memcpy(out + i, res, (n - i) * sizeof(float));
  }
}

ST_INLINE V8f fabs8(V8f x) { return (V8f)((V8i)x & 0x7fffffff); }
ST_INLINE V8i not_below(V8f x, float limit) { return !(fabs8(x) < limit); }  // also NaN
// Lanes with |x| >= limit or NaN, as lane bits.
ST_INLINE uint32_t not_below_bits(V8f x, float limit) {
#if defined(__AVX512F__) && defined(__AVX512VL__)
  return uint32_t(_mm256_cmp_ps_mask((__m256)fabs8(x), _mm256_set1_ps(limit), _CMP_NLT_UQ));
#else
  const V8i m = not_below(x, limit);
  uint32_t bits = 0;
  for (int k = 0; k < 8; ++k) bits |= uint32_t(m[k] != 0) << k;
  return bits;
#endif
}
ST_INLINE V8i is_nan(V8f x) { return x != x; }
constexpr float kTrigLimit = 1048576.0f;  // 2^20
constexpr float kInf = __builtin_inff();

}  // namespace

void sin(const float* x, float* out, size_t n) {
  map1_checked(
      x, out, n,
      [](V8f xf) {
        V8d v = sin_core(widen(xf));
        V8f r = narrow(v);
        return Checked{r, not_below_bits(xf, kTrigLimit) | near_tie(v)};
      },
      [](float v) { return std::sin(v); });
}

void cos(const float* x, float* out, size_t n) {
  map1_checked(
      x, out, n,
      [](V8f xf) {
        V8d v = cos_core(widen(xf));
        V8f r = narrow(v);
        return Checked{r, not_below_bits(xf, kTrigLimit) | near_tie(v)};
      },
      [](float v) { return std::cos(v); });
}

void tan(const float* x, float* out, size_t n) {
  map1(
      x, out, n,
      [](V8f xf) {
        V8d xd = widen(xf);
        SinCos sc = sincos_reduced(xd);
        V8d v = vsel((sc.q & 1) != 0, -sc.c / sc.s, sc.s / sc.c);
        return narrow(vsel(xd == 0.0, xd, v));
      },
      [](V8f xf) { return not_below(xf, kTrigLimit); }, [](float v) { return std::tan(v); });
}

void exp(const float* x, float* out, size_t n) {
  map1(
      x, out, n,
      [](V8f xf) {
        V8d z = widen(xf);
        z = vsel(z > 300.0, splat(300.0), vsel(z < -300.0, splat(-300.0), z));
        return narrow(exp_core(z));
      },
      [](V8f xf) { return not_below(xf, kInf); }, [](float v) { return std::exp(v); });
}

void exp2(const float* x, float* out, size_t n) {
  map1(
      x, out, n,
      [](V8f xf) {
        V8d z = widen(xf);
        z = vsel(z > 400.0, splat(400.0), vsel(z < -400.0, splat(-400.0), z));
        return narrow(exp_core(z * kLn2));
      },
      [](V8f xf) { return not_below(xf, kInf); }, [](float v) { return std::exp2(v); });
}

// log and log2 outside (0, inf) take the C library's values in the vector code: NaN
// below zero (and for NaN), -Inf at ±0, +Inf at +Inf. Traces often feed them negative
// values (log2(0.5 * log2(r)) for r < 2, computed on every lane after if-conversion), and
// a scalar library call per such lane was most of their cost.
ST_INLINE V8f log_specials(V8f xf, V8f r) {
  const V8i ok = (xf > 0.0f) & (xf < kInf);
  const V8f special = xf == 0.0f ? V8f{} - kInf : (xf == kInf ? xf : V8f{} + __builtin_nanf(""));
  return ok ? r : (xf != xf ? xf : special);
}
ST_INLINE V8f log_domain(V8f xf) {  // the argument the core sees: 1 where special
  const V8i ok = (xf > 0.0f) & (xf < kInf);
  return ok ? xf : V8f{} + 1.0f;
}
ST_INLINE V8i no_lanes(V8f xf) { return (V8i)xf & 0; }

void log(const float* x, float* out, size_t n) {
  map1(
      x, out, n, [](V8f xf) { return log_specials(xf, narrow(log_core(widen(log_domain(xf))))); }, no_lanes,
      [](float v) { return std::log(v); });
}

void log2(const float* x, float* out, size_t n) {
  map1(
      x, out, n,
      [](V8f xf) {
        LogParts p = log_parts(widen(log_domain(xf)));
        return log_specials(xf, narrow(vfma(p.log_m, splat(kLog2e), p.e)));
      },
      no_lanes, [](float v) { return std::log2(v); });
}

void pow(const float* x, const float* y, float* out, size_t n) {
  map2(
      x, y, out, n,
      [](V8f xf, V8f yf) {
        V8d z = widen(yf) * log_core(widen(xf));
        z = vsel(z > 300.0, splat(300.0), vsel(z < -300.0, splat(-300.0), z));
        return narrow(exp_core(z));
      },
      [](V8f xf, V8f yf) { return (!((xf > 0.0f) & (xf < kInf))) | not_below(yf, kInf); },
      [](float a, float b) { return std::pow(a, b); });
}

void atan(const float* x, float* out, size_t n) {
  map1(
      x, out, n,
      [](V8f xf) {
        V8d xd = widen(xf);
        return narrow(vcopysign(atan_core(vabs(xd)), xd));
      },
      [](V8f xf) { return is_nan(xf); }, [](float v) { return std::atan(v); });
}

void atan2(const float* y, const float* x, float* out, size_t n) {
  map2(
      y, x, out, n,
      [](V8f yf, V8f xf) {
        V8d yd = widen(yf), xd = widen(xf);
        V8d ay = vabs(yd), ax = vabs(xd);
        V8l swap = ay > ax;
        V8d r = atan_core(vsel(swap, ax / ay, ay / ax));
        r = vsel(swap, kPi2 - r, r);
        r = vsel((V8l)xd < 0, kPi - r, r);  // sign bit of x (also -0)
        return narrow(vcopysign(r, yd));
      },
      [](V8f yf, V8f xf) { return not_below(yf, kInf) | not_below(xf, kInf) | ((yf == 0.0f) & (xf == 0.0f)); },
      [](float a, float b) { return std::atan2(a, b); });
}

void asin(const float* x, float* out, size_t n) {
  map1(
      x, out, n,
      [](V8f xf) {
        V8d xd = widen(xf), a = vabs(xd);
        V8d q = a / vsqrt((1.0 - a) * (1.0 + a));
        return narrow(vcopysign(atan_core(q), xd));
      },
      [](V8f xf) { return not_below(xf, 1.0f); }, [](float v) { return std::asin(v); });
}

void acos(const float* x, float* out, size_t n) {
  map1(
      x, out, n,
      [](V8f xf) {
        V8d xd = widen(xf);
        return narrow(2.0 * atan_core(vsqrt((1.0 - xd) / (1.0 + xd))));
      },
      [](V8f xf) { return not_below(xf, 1.0f); }, [](float v) { return std::acos(v); });
}

void sinh(const float* x, float* out, size_t n) {
  map1(
      x, out, n,
      [](V8f xf) {
        V8d xd = widen(xf), a = vmin(vabs(xd), 100.0);
        V8d e = exp_core(a);
        V8d v = vsel(a < 0.5, sinh_small(a), 0.5 * (e - 1.0 / e));
        return narrow(vcopysign(v, xd));
      },
      [](V8f xf) { return is_nan(xf); }, [](float v) { return std::sinh(v); });
}

void cosh(const float* x, float* out, size_t n) {
  map1(
      x, out, n,
      [](V8f xf) {
        V8d e = exp_core(vmin(vabs(widen(xf)), 100.0));
        return narrow(0.5 * (e + 1.0 / e));
      },
      [](V8f xf) { return is_nan(xf); }, [](float v) { return std::cosh(v); });
}

void tanh(const float* x, float* out, size_t n) {
  map1(
      x, out, n,
      [](V8f xf) {
        V8d xd = widen(xf), a = vmin(vabs(xd), 20.0);
        V8d e = exp_core(a), ei = 1.0 / e;
        V8d s = vsel(a < 0.5, sinh_small(a), 0.5 * (e - ei));
        return narrow(vcopysign(s / (0.5 * (e + ei)), xd));
      },
      [](V8f xf) { return is_nan(xf); }, [](float v) { return std::tanh(v); });
}

void asinh(const float* x, float* out, size_t n) {
  map1(
      x, out, n,
      [](V8f xf) {
        V8d xd = widen(xf), a = vabs(xd);
        V8d root = vsqrt(a * a + 1.0);
        V8d small = log1p_small(a + a * a / (1.0 + root));
        V8d big = log_core(a + root);
        return narrow(vcopysign(vsel(a < 0.5, small, big), xd));
      },
      [](V8f xf) { return not_below(xf, kInf); }, [](float v) { return std::asinh(v); });
}

void acosh(const float* x, float* out, size_t n) {
  map1(
      x, out, n,
      [](V8f xf) {
        V8d xd = widen(xf), t = xd - 1.0;
        V8d small = log1p_small(t + vsqrt(t * (2.0 + t)));
        V8d big = log_core(xd + vsqrt(xd * xd - 1.0));
        return narrow(vsel(t < 0.1, small, big));
      },
      [](V8f xf) { return !((xf >= 1.0f) & (xf < kInf)); }, [](float v) { return std::acosh(v); });
}

void atanh(const float* x, float* out, size_t n) {
  map1(
      x, out, n,
      [](V8f xf) {
        V8d xd = widen(xf), a = vabs(xd);
        V8d big = 0.5 * log_core((1.0 + a) / (1.0 - a));
        return narrow(vcopysign(vsel(a < 0.25, atanh_series(a), big), xd));
      },
      [](V8f xf) { return not_below(xf, 1.0f); }, [](float v) { return std::atanh(v); });
}

void sqrt(const float* x, float* out, size_t n) {
  size_t i = 0;
#if defined(__AVX512F__)
  for (; i + 16 <= n; i += 16) _mm512_storeu_ps(out + i, _mm512_maskz_sqrt_ps(0xffff, _mm512_loadu_ps(x + i)));
#endif
  for (; i < n; ++i) out[i] = std::sqrt(x[i]);
}

void inversesqrt(const float* x, float* out, size_t n) {
  size_t i = 0;
#if defined(__AVX512F__)
  const __m512 one = _mm512_set1_ps(1.0f);
  for (; i + 16 <= n; i += 16)
    _mm512_storeu_ps(out + i, _mm512_div_ps(one, _mm512_maskz_sqrt_ps(0xffff, _mm512_loadu_ps(x + i))));
#endif
  for (; i < n; ++i) out[i] = 1.0f / std::sqrt(x[i]);
}

UnaryKernel unary_kernel(Op op) {
  switch (op) {
    case Op::Sin: return &sin;
    case Op::Cos: return &cos;
    case Op::Tan: return &tan;
    case Op::Asin: return &asin;
    case Op::Acos: return &acos;
    case Op::Atan: return &atan;
    case Op::Sinh: return &sinh;
    case Op::Cosh: return &cosh;
    case Op::Tanh: return &tanh;
    case Op::Asinh: return &asinh;
    case Op::Acosh: return &acosh;
    case Op::Atanh: return &atanh;
    case Op::Exp: return &exp;
    case Op::Exp2: return &exp2;
    case Op::Log: return &log;
    case Op::Log2: return &log2;
    case Op::Sqrt: return &sqrt;
    case Op::InverseSqrt: return &inversesqrt;
    default: return nullptr;
  }
}

BinaryKernel binary_kernel(Op op) {
  switch (op) {
    case Op::Pow: return &pow;
    case Op::Atan2: return &atan2;
    default: return nullptr;
  }
}

int ulp_bound_vs_libm(Op op) {
  switch (op) {
    case Op::Sqrt:
    case Op::InverseSqrt:
    case Op::Sin:  // near-tie lanes go to glibc, see near_tie()
    case Op::Cos: return 0;
    // glibc's float versions of these are up to 2 ulp off the exact value; ours are
    // correctly rounded in practice, so the two may differ by 2 ulp.
    case Op::Cosh:
    case Op::Sinh:
    case Op::Tanh:
    case Op::Asinh:
    case Op::Acosh:
    case Op::Atanh:
    case Op::Tan: return 2;
    default: return unary_kernel(op) || binary_kernel(op) ? 1 : 0;
  }
}

}  // namespace st::vm
