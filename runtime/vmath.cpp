#include "runtime/vmath.h"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>

#if defined(__AVX__)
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
typedef uint64_t V8u __attribute__((vector_size(64)));
typedef float V8f __attribute__((vector_size(32)));
typedef int32_t V8i __attribute__((vector_size(32)));

#define ST_INLINE static inline __attribute__((always_inline))

ST_INLINE V8d splat(double v) { return V8d{} + v; }
ST_INLINE V8d vsel(V8l m, V8d a, V8d b) { return m ? a : b; }
#if !defined(__AVX512F__) && defined(__AVX__)
// Halves of 4 lanes, for the 256-bit instructions GCC's generic code does not reach.
typedef double V4d __attribute__((vector_size(32)));
ST_INLINE V4d low4(V8d a) { return __builtin_shufflevector(a, a, 0, 1, 2, 3); }
ST_INLINE V4d high4(V8d a) { return __builtin_shufflevector(a, a, 4, 5, 6, 7); }
ST_INLINE V8d join4(V4d l, V4d h) { return __builtin_shufflevector(l, h, 0, 1, 2, 3, 4, 5, 6, 7); }
#endif
ST_INLINE V8d vfma(V8d a, V8d b, V8d c) {
#if defined(__AVX512F__)
  return (V8d)_mm512_fmadd_pd((__m512d)a, (__m512d)b, (__m512d)c);
#elif defined(__FMA__)
  return join4((V4d)_mm256_fmadd_pd((__m256d)low4(a), (__m256d)low4(b), (__m256d)low4(c)),
               (V4d)_mm256_fmadd_pd((__m256d)high4(a), (__m256d)high4(b), (__m256d)high4(c)));
#else
  V8d r;
  for (int i = 0; i < 8; ++i) r[i] = std::fma(a[i], b[i], c[i]);
  return r;
#endif
}
ST_INLINE V8d vsqrt(V8d x) {
#if defined(__AVX512F__)
  return (V8d)_mm512_maskz_sqrt_pd(0xff, (__m512d)x);  // maskz: no "undefined" source operand
#elif defined(__AVX__)
  return join4((V4d)_mm256_sqrt_pd((__m256d)low4(x)), (V4d)_mm256_sqrt_pd((__m256d)high4(x)));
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
// z clamped to [-limit, limit], one vminpd and one vmaxpd (a NaN z gives +limit: only in
// lanes the kernels recompute with the C library).
ST_INLINE V8d vclamp(V8d z, double limit) {
#if defined(__AVX512F__)
  // maskz: no "undefined" source operand, which GCC 12 warns about
  return (V8d)_mm512_maskz_max_pd(0xff, _mm512_maskz_min_pd(0xff, (__m512d)z, (__m512d)splat(limit)),
                                  (__m512d)splat(-limit));
#else
  z = vsel(z < limit, z, splat(limit));
  return vsel(z > -limit, z, splat(-limit));
#endif
}
// Round to nearest integer for |x| < 2^51 (exact under round-to-nearest).
ST_INLINE V8d vrint(V8d x) { return (x + 0x1.8p52) - 0x1.8p52; }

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
// e^r = sum r^n / n!, n <= 6: truncation < 4.8e-16 relative for |r| <= ln2/32 + 2^-40
// (the reduced argument of exp_core).
constexpr auto kExp = make_table<7>([](int n) { return inv_factorial(n); });
// log1p r = r + r^2 sum_m (-1)^(m+1) r^m / (m+2), m <= 8 (degree 10): the first omitted
// term r^11/11 is below 6.6e-17 |r| for |r| <= 0.0306 (the reduced argument of
// log_reduce), below 9e-17 of log y itself. For pow, whose y log x reaches |z| = 104
// before the float result overflows, that is below 1e-14 of absolute error in z, far
// below the 3e-13 budget.
constexpr auto kLog1p = make_table<9>([](int m) { return (m % 2 ? 1.0 : -1.0) / (m + 2); });
// atanh s = s sum s^2k / (2k+1), k <= 14: truncation < 1e-18 for |s| <= 0.25.
constexpr auto kAtanh = make_table<15>([](int k) { return 1.0 / (2 * k + 1); });
// atan t = t sum (-1)^k t^2k / (2k+1), k <= 4: truncation < 1.2e-16 relative for
// |t| <= 0.0323 (the reduced argument of atan2).
constexpr auto kAtanSmall = make_table<5>([](int k) { return (k % 2 ? -1.0 : 1.0) / (2 * k + 1); });
// sinh a = a sum a^2k / (2k+1)!, k <= 8, used for |a| < 0.5.
constexpr auto kSinh = make_table<9>([](int k) { return inv_factorial(2 * k + 1); });

constexpr double kPi = 3.141592653589793238;
constexpr double kPi2 = 1.570796326794896619;
constexpr double kTwoOverPi = 0.636619772367581343;
constexpr double kLog2e = 1.442695040888963407;
constexpr double kLn2 = 0.693147180559945309;
// pi/2 = kPio2hi + kPio2lo + O(2^-107). For a float |x| < 2^20 and the integer k nearest
// to x * 2/pi, x - k * kPio2hi is exact in one fma: when k != 0 both terms are multiples
// of 2^-52 and the difference is below 1 in magnitude. The second fma adds the low part
// with one rounding; the neglected rest is below 2^-87 absolute.
constexpr double kPio2hi = 0x1.921fb54442d18p+0;
constexpr double kPio2lo = 0x1.1a62633145c07p-54;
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

// --- table lookups: 16 doubles, one vpermt2pd per lookup ------------------------------
// The tables are computed at compile time: GCC folds std::log, std::exp2 and std::atan of
// constants with MPFR, so every entry is the correctly rounded double.
struct Table16 {
  double v[16];
};
ST_INLINE V8d lookup(const Table16& t, V8l idx) {  // t.v[idx & 15] per lane
#if defined(__AVX512F__)
  return (V8d)_mm512_permutex2var_pd(_mm512_loadu_pd(t.v), (__m512i)idx, _mm512_loadu_pd(t.v + 8));
#else
  V8d r;
  for (int k = 0; k < 8; ++k) r[k] = t.v[idx[k] & 15];
  return r;
#endif
}
// Round to an integer k for |x| < 2^51, keeping k's two's complement in the low bits of
// the result (x + 1.5 * 2^52 rounds x's fraction away): k = shifted - kShift.
constexpr double kShift = 0x1.8p52;
ST_INLINE V8d shift_round(V8d x) { return x + kShift; }

// --- exp: e^z = 2^(k/16) e^r, k = round(z 16/ln2), r = z - k ln2/16 ------------------
// Entry j: the bits of 2^(j/16) minus j << 48, so that adding k << 48 (k = 16 e + j, mod
// 2^64) gives the bits of 2^e 2^(j/16) in one integer add (the trick of glibc's exp).
// 2^(j/16), correctly rounded, as literals: std::exp2 is not constexpr in every compiler.
constexpr double kExp2Sixteenths[16] = {
    0x1p+0,              0x1.0b5586cf9890fp+0, 0x1.172b83c7d517bp+0, 0x1.2387a6e756238p+0,
    0x1.306fe0a31b715p+0, 0x1.3dea64c123422p+0, 0x1.4bfdad5362a27p+0, 0x1.5ab07dd485429p+0,
    0x1.6a09e667f3bcdp+0, 0x1.7a11473eb0187p+0, 0x1.8ace5422aa0dbp+0, 0x1.9c49182a3f09p+0,
    0x1.ae89f995ad3adp+0, 0x1.c199bdd85529cp+0, 0x1.d5818dcfba487p+0, 0x1.ea4afa2a490dap+0};
constexpr Table16 kExp2Frac = [] {
  Table16 t{};
  for (int j = 0; j < 16; ++j)
    t.v[j] = std::bit_cast<double>(std::bit_cast<int64_t>(kExp2Sixteenths[j]) - (int64_t(j) << 48));
  return t;
}();
static_assert(std::bit_cast<int64_t>(kExp2Frac.v[8]) + (int64_t(8) << 48) ==
              std::bit_cast<int64_t>(0x1.6a09e667f3bcdp+0));  // sqrt 2, correctly rounded

// 2^(k/16) e^r, with shifted = shift_round(k) for |k| < 2^15 (so 2^(k/16) is a normal double)
// and |r| <= ln2/32 + 2^-40. Relative error: the series' 4.8e-16 plus a few roundings.
ST_INLINE V8d exp_finish(V8d shifted, V8d r) {
  const V8u ki = (V8u)shifted;  // k in the low 16 bits
  const V8d scale = (V8d)((V8u)lookup(kExp2Frac, (V8l)ki) + (ki << 48));
  return scale * horner(r, kExp.c);
}

// e^z for |z| <= 300 (caller clamps). k ln2hi/16 is exact (|k| < 2^13, 40-bit ln2hi), so
// r = z - k ln2/16 carries only the final rounding and ln2lo's 2^-87. NaN lanes give
// garbage (no trap); the kernels recompute them.
ST_INLINE V8d exp_core(V8d z) {
  const V8d shifted = shift_round(z * (16 / kLn2));
  const V8d k = shifted - kShift;
  const V8d r = vfma(-k, splat(kLn2lo / 16), vfma(-k, splat(kLn2hi / 16), z));
  return exp_finish(shifted, r);
}

ST_INLINE V8d atanh_series(V8d s) { return s * horner(s * s, kAtanh.c); }

// --- log: y = 2^k z, log y = k ln2 + log c + log1p(z / c - 1) ------------------------
// y's bits minus those of kLogOff split y into k (the exponent field) and z in
// [0.69921875, 1.3984375) whose 4 bits after the offset pick a bin i (glibc's layout).
// 1/c is the mean of 1/lo and 1/hi over the bin [lo, hi), so r = z/c - 1 spans
// [(lo - hi)/2hi, (hi - lo)/2lo]: |r| <= 0.0306 in the widest bin, [1.0234375, 1.0859375).
// The bin around 1 has c = 1 exactly, so log y near 1 is log1p(r) alone and keeps its
// relative accuracy; in every other bin |log z| >= 0.0197 > |r| / 1.6.
// r = fma(z, 1/c, -1) has one rounding and no division; log c is -log of the double 1/c.
constexpr int64_t kLogOff = 0x3fe6600000000000;  // 0.69921875
constexpr int kLogBinOfOne = int((0x3ff0000000000000 - kLogOff) >> 48);
static_assert(kLogBinOfOne == 9);
struct LogTable {
  Table16 invc, logc;
};
constexpr LogTable kLogTable = [] {
  LogTable t{};
  for (int i = 0; i < 16; ++i) {
    const double lo = std::bit_cast<double>(kLogOff + (int64_t(i) << 48));
    const double hi = std::bit_cast<double>(kLogOff + (int64_t(i + 1) << 48));
    t.invc.v[i] = i == kLogBinOfOne ? 1.0 : (lo + hi) / (2 * lo * hi);
    t.logc.v[i] = -std::log(t.invc.v[i]);
  }
  return t;
}();

// For a positive finite normal double (other lanes: garbage, no trap).
struct LogReduced {
  V8d k, logc, r;
};
ST_INLINE LogReduced log_reduce(V8d y) {
  const V8l bits = (V8l)y;
  const V8l tmp = bits - kLogOff;
  const V8l bin = tmp >> 48;  // the lookup keeps the low 4 bits
  const V8d z = (V8d)(bits - (tmp & (int64_t)0xfff0000000000000ULL));
  return {__builtin_convertvector(tmp >> 52, V8d), lookup(kLogTable.logc, bin),
          vfma(z, lookup(kLogTable.invc, bin), splat(-1.0))};
}
ST_INLINE V8d log1p_reduced(V8d r) { return vfma(r * r, horner(r, kLog1p.c), r); }
// k ln2hi + log c in one rounding (k ln2hi exact for |k| < 2^13), then the small parts.
// Relative error a few 1e-16: near 1 (k = 0, c = 1) the result is log1p(r) itself, and
// elsewhere |log y| >= 0.019 is not much below |r|.
ST_INLINE V8d log_core(V8d y) {
  const LogReduced p = log_reduce(y);
  return vfma(p.k, splat(kLn2hi), p.logc) + vfma(p.k, splat(kLn2lo), log1p_reduced(p.r));
}
// log(1 + u) for 0 <= u <= 0.66.
ST_INLINE V8d log1p_small(V8d u) { return 2.0 * atanh_series(u / (2.0 + u)); }

// ~1/d for d > 0: to 2^-14 relative (vrcp14pd; the generic build divides).
ST_INLINE V8d vrcp_approx(V8d d) {
#if defined(__AVX512F__)
  return (V8d)_mm512_maskz_rcp14_pd(0xff, (__m512d)d);  // maskz: no "undefined" source
#else
  return 1.0 / d;
#endif
}
// num / den for 0 < den < 2^1000 without a division (vdivpd is the slowest instruction in
// these kernels): two Newton steps take the reciprocal's error from 2^-14 to 2^-28 to
// below 2^-52.9; with the product the quotient is within 2.3 * 2^-53 relative.
ST_INLINE V8d div_newton(V8d num, V8d den) {
  V8d r = vrcp_approx(den);
  r = vfma(r, vfma(-den, r, splat(1.0)), r);
  r = vfma(r, vfma(-den, r, splat(1.0)), r);
  return num * r;
}
// atan(j/16), j < 16.
constexpr Table16 kAtanSixteenths = [] {
  Table16 t{};
  for (int j = 0; j < 16; ++j) t.v[j] = std::atan(j / 16.0);
  return t;
}();
// atan(n / d) for 0 <= n <= d, d > 0 normal, with one approximate reciprocal for the bin
// and none of the divisions: c = j/16 nearest to n/d (j <= 15; the 2^-14 of the estimate
// only moves bin edges), atan(n/d) = atan(c) + atan(t), t = (n - c d) / (d + c n), both
// fmas exact but for one rounding. |t| <= 1/32 + 2^-14 for j < 15 and (1/16)/(1 + 15/16)
// = 0.0323 for j = 15, where kAtanSmall's truncation is 1.2e-16 relative; j = 0 gives
// t = n/d exactly as a quotient (tiny ratios keep their relative accuracy).
ST_INLINE V8d atan_ratio(V8d n, V8d d) {
  V8d q16 = n * vrcp_approx(d) * 16.0;
  q16 = vsel(q16 > 15.0, splat(15.0), q16);
  const V8d shifted = shift_round(q16);
  const V8d c = (shifted - kShift) * 0.0625;
  const V8d t = div_newton(vfma(-c, d, n), vfma(c, n, d));
  return lookup(kAtanSixteenths, (V8l)shifted) + t * horner(t * t, kAtanSmall.c);
}

// atan(n / d) in [0, pi/2] for finite n, d >= 0, not both zero: atan2 in the first
// quadrant, atan_ratio on the smaller over the larger.
ST_INLINE V8d atan_quotient(V8d n, V8d d) {
  const V8l swap = n > d;
  const V8d r = atan_ratio(vsel(swap, d, n), vsel(swap, n, d));
  return vsel(swap, kPi2 - r, r);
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
#if defined(__AVX__)
  return !_mm256_testz_si256((__m256i)m, (__m256i)m);  // one vptest, not four extracts
#else
  uint64_t w[4];
  std::memcpy(w, &m, sizeof w);
  return (w[0] | w[1] | w[2] | w[3]) != 0;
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
      // Lanes from memory (src), not from xf: indexing xf kept it on the stack in every block.
      float res[8];
      int32_t m[8];
      std::memcpy(res, &r, sizeof res);
      std::memcpy(m, &sp, sizeof m);
      for (int k = 0; k < 8; ++k)
        if (m[k]) res[k] = libm(src[k]);
      std::memcpy(&r, res, sizeof r);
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
      float res[8];  // lanes from memory, as in map1
      int32_t m[8];
      std::memcpy(res, &r, sizeof res);
      std::memcpy(m, &sp, sizeof m);
      for (int k = 0; k < 8; ++k)
        if (m[k]) res[k] = libm(sa[k], sb[k]);
      std::memcpy(&r, res, sizeof r);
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
ST_INLINE V8i is_nan(V8f x) { return x != x; }
constexpr float kTrigLimit = 1048576.0f;  // 2^20
constexpr float kInf = __builtin_inff();

// --- sin and cos: glibc's own algorithm, lane by lane --------------------------------
// Sine hashes (fract(sin(x) * 43758.5453)) turn any last-bit difference into a visible
// one, so sin and cos must be glibc's sinf/cosf bit for bit (the reference interpreter
// calls them; llvmpipe agrees with glibc's roundings more often than with the correctly
// rounded ones). glibc (2.28 on, sysdeps/ieee754/flt-32/s_sinf.c and sincosf.h) computes
// them in double: a reduction to r in [-pi/4, pi/4] with quadrant n (one multiply and
// fma below 120; 2/pi to 96 bits in integer arithmetic above), then a degree-7 sine or
// degree-8 cosine polynomial in r. What follows is that computation, operation for
// operation, with the fused multiply-adds where glibc's FMA build (the one it selects on
// every CPU with FMA, which an AVX-512 build implies) has them, so the roundings are the
// same. Constants are glibc's (__sincosf_table, __inv_pio4). Checked for all 2^32 floats
// by vmath_test's DISABLED_...ForEveryFloat.
namespace glibc {
constexpr double kHalfPiInvScaled = 0x1.45f306dc9c883p+23;  // 2/pi * 2^24
constexpr double kHalfPi = 0x1.921fb54442d18p+0;
constexpr double kPiScaled = 0x1.921fb54442d18p-62;  // pi * 2^-63
constexpr double kC0 = 1.0, kC1 = -0x1.ffffffd0c621cp-2, kC2 = 0x1.55553e1068f19p-5, kC3 = -0x1.6c087e89a359dp-10,
                 kC4 = 0x1.99343027bf8c3p-16;
constexpr double kS1 = -0x1.555545995a603p-3, kS2 = 0x1.1107605230bc4p-7, kS3 = -0x1.994eb3774cf24p-13;
// Entry i: 32 bits of the binary fraction of 2/pi, from bit 8 (i - 3) on (bits before the
// point are 0).
constexpr uint32_t kInvPio4[24] = {0x000000a2, 0x0000a2f9, 0x00a2f983, 0xa2f9836e, 0xf9836e4e, 0x836e4e44,
                                   0x6e4e4415, 0x4e441529, 0x441529fc, 0x1529fc27, 0x29fc2757, 0xfc2757d1,
                                   0x2757d1f5, 0x57d1f534, 0xd1f534dd, 0xf534ddc0, 0x34ddc0db, 0xddc0db62,
                                   0xc0db6295, 0xdb629599, 0x6295993c, 0x95993c43, 0x993c4390, 0x3c439041};
}  // namespace glibc

typedef uint32_t V8ui __attribute__((vector_size(32)));

#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
// The AVX-512 form (mask registers, 32-bit quadrants): the same operations as the generic
// glibc_sinf below, in half the instructions. (GCC 12's intrinsic headers pass an
// "undefined" vector to the unmasked forms and then warn about it.)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
template <int Offset>
ST_INLINE __m512i inv_pio4_at(__m512i idx) {
  static constexpr auto table = [] {
    struct { uint64_t v[16]; } t{};
    for (int i = 0; i < 16; ++i) t.v[i] = glibc::kInvPio4[i + Offset];
    return t;
  }();
  return _mm512_permutex2var_epi64(_mm512_loadu_si512(table.v), idx, _mm512_loadu_si512(table.v + 8));
}

ST_INLINE __m256 glibc_sinf(__m256 xf, bool want_cos) {
  const __m256i bits = _mm256_castps_si256(xf);
  const __m256i top = _mm256_and_si256(_mm256_srli_epi32(bits, 20), _mm256_set1_epi32(0x7ff));  // abstop12
  const __mmask8 medium = _mm256_cmplt_epi32_mask(top, _mm256_set1_epi32(0x42f));  // |x| < 120
  const __mmask8 finite = _mm256_cmplt_epi32_mask(top, _mm256_set1_epi32(0x7f8));
  const __m512d x = _mm512_cvtps_pd(xf);
  // |x| < 120: n = x * 2/pi rounded (via the scaled truncation glibc uses), r = x - n pi/2.
  // Below 0.75 (glibc's "|x| < pi/4" test) this gives n = 0 and r = x, its other branch.
  const __m256i t = _mm512_cvttpd_epi32(_mm512_maskz_mul_pd(medium, x, _mm512_set1_pd(glibc::kHalfPiInvScaled)));
  __m256i n = _mm256_srai_epi32(_mm256_add_epi32(t, _mm256_set1_epi32(0x800000)), 24);
  __m512d r = _mm512_fnmadd_pd(_mm512_cvtepi32_pd(n), _mm512_set1_pd(glibc::kHalfPi), x);
  __m256i q = n;  // quadrant for the signs; n's parity picks the polynomial
  if (const __mmask8 large = finite & ~medium) {
    // x * 2/pi modulo 4 as a 2.62 fixed-point number, from 96 bits of 2/pi aligned to x's
    // exponent (glibc's reduce_large).
    const __m512i xi = _mm512_cvtepu32_epi64(bits);
    const __m512i idx = _mm512_and_si512(_mm512_srli_epi64(xi, 26), _mm512_set1_epi64(15));
    const __m512i m = _mm512_sllv_epi64(
        _mm512_or_si512(_mm512_and_si512(xi, _mm512_set1_epi64(0x7fffff)), _mm512_set1_epi64(0x800000)),
        _mm512_and_si512(_mm512_srli_epi64(xi, 23), _mm512_set1_epi64(7)));
    __m512i fixed = _mm512_or_si512(_mm512_srli_epi64(_mm512_mul_epu32(m, inv_pio4_at<8>(idx)), 32),
                                    _mm512_slli_epi64(_mm512_mul_epu32(m, inv_pio4_at<0>(idx)), 32));
    fixed = _mm512_add_epi64(fixed, _mm512_mul_epu32(m, inv_pio4_at<4>(idx)));
    const __m512i rounded = _mm512_add_epi64(fixed, _mm512_set1_epi64(int64_t(1) << 61));
    fixed = _mm512_sub_epi64(fixed, _mm512_and_si512(rounded, _mm512_set1_epi64(int64_t(0xc000000000000000ull))));
    const __m256i nl = _mm512_cvtepi64_epi32(_mm512_srli_epi64(rounded, 62));
    r = _mm512_mask_mul_pd(r, large, _mm512_cvtepi64_pd(fixed), _mm512_set1_pd(glibc::kPiScaled));
    n = _mm256_mask_mov_epi32(n, large, nl);
    q = _mm256_mask_add_epi32(q, large, nl, _mm256_srli_epi32(bits, 31));
  }
  const __m512d sign_bit = _mm512_set1_pd(-0.0);
  const __m512d x2 = _mm512_mul_pd(r, r);
  // sin(r) times glibc's sign[q & 3] = {1, -1, -1, 1} (a multiply by +-1: exact).
  const __mmask8 negate = _mm256_test_epi32_mask(_mm256_xor_si256(q, _mm256_srli_epi32(q, 1)), _mm256_set1_epi32(1));
  const __m512d xs = _mm512_mask_xor_pd(r, negate, r, sign_bit);
  const __m512d x3 = _mm512_mul_pd(x2, xs), x7 = _mm512_mul_pd(x2, x3);
  const __m512d sin_poly =
      _mm512_fmadd_pd(_mm512_fmadd_pd(x2, _mm512_set1_pd(glibc::kS3), _mm512_set1_pd(glibc::kS2)), x7,
                      _mm512_fmadd_pd(x3, _mm512_set1_pd(glibc::kS1), xs));
  const __m512d x4 = _mm512_mul_pd(x2, x2), x6 = _mm512_mul_pd(x2, x4);
  __m512d cos_poly = _mm512_fmadd_pd(
      _mm512_fmadd_pd(x2, _mm512_set1_pd(glibc::kC4), _mm512_set1_pd(glibc::kC3)), x6,
      _mm512_fmadd_pd(x4, _mm512_set1_pd(glibc::kC2),
                      _mm512_fmadd_pd(x2, _mm512_set1_pd(glibc::kC1), _mm512_set1_pd(glibc::kC0))));
  // For q & 2 glibc uses its second table, the cosine coefficients negated: under
  // round-to-nearest that is exactly the negated polynomial (never zero).
  cos_poly = _mm512_mask_xor_pd(cos_poly, _mm256_test_epi32_mask(q, _mm256_set1_epi32(2)), cos_poly, sign_bit);
  const __mmask8 odd = _mm256_test_epi32_mask(n, _mm256_set1_epi32(1));
  __m256 res = _mm512_cvtpd_ps(want_cos ? _mm512_mask_blend_pd(odd, cos_poly, sin_poly)
                                        : _mm512_mask_blend_pd(odd, sin_poly, cos_poly));
  // |x| < 2^-12: x itself (sin) or 1 (cos); Inf and NaN: NaN.
  const __mmask8 normal = finite & _mm256_cmpge_epi32_mask(top, _mm256_set1_epi32(0x398));
  if (normal != 0xff) [[unlikely]] {
    const __mmask8 tiny = _mm256_cmplt_epi32_mask(top, _mm256_set1_epi32(0x398));
    res = _mm256_mask_mov_ps(res, tiny, want_cos ? _mm256_set1_ps(1.0f) : xf);
    res = _mm256_mask_sub_ps(res, ~finite, xf, xf);
  }
  return res;
}

// out[i] = glibc sinf/cosf of x[i], 8 lanes at a time.
ST_INLINE void glibc_sinf_blocks(const float* x, float* out, size_t n, bool want_cos) {
  size_t i = 0;
  for (; i + 8 <= n; i += 8) _mm256_storeu_ps(out + i, glibc_sinf(_mm256_loadu_ps(x + i), want_cos));
  if (i < n) {
    const __mmask8 tail = __mmask8((1u << (n - i)) - 1);
    _mm256_mask_storeu_ps(out + i, tail, glibc_sinf(_mm256_maskz_loadu_ps(tail, x + i), want_cos));
  }
}

// Sine hashes take one argument per lattice cell, so neighbouring lanes repeat it in runs
// (in fbm's octaves, runs of 5 to 160 pixels). Each run's value is computed once: the run
// heads (lanes whose bits differ from the previous lane's) are compressed into a dense
// array (vpcompressd), evaluated, and read back by rank, every lane taking its run head's
// value. The results are the same bits, sin being a function of its argument alone. A
// piece where most lanes are heads is evaluated directly, and one whose first 64 lanes
// are mostly heads stops compressing there (a full compression pass only slows distinct
// arguments down). vpopcntd, for the ranks, is in AVX-512 CPUs from Ice Lake on;
// others take the direct path. Shaders with long runs, such as the conformance shader
// fbm_warp, gain the most (bench_executor_speed times them).
#if defined(__AVX512VPOPCNTDQ__)
constexpr size_t kRunPiece = 256;

ST_INLINE void glibc_sinf_runs(const float* x, float* out, size_t n, bool want_cos) {
  alignas(64) float heads[kRunPiece + 16], values[kRunPiece + 32];
  __mmask16 head_masks[kRunPiece / 16];
  const size_t blocks = (n + 15) / 16;
  size_t m = 0;
  uint32_t first;
  std::memcpy(&first, x, 4);
  __m512i prev = _mm512_set1_epi32(int(~first));  // lane 0 is a head
  for (size_t b = 0; b < blocks; ++b) {
    const size_t i = b * 16;
    const __mmask16 valid = i + 16 <= n ? __mmask16(0xffff) : __mmask16((1u << (n - i)) - 1);
    const __m512i v = _mm512_maskz_loadu_epi32(valid, x + i);
    const __mmask16 h = _mm512_mask_cmpneq_epi32_mask(valid, v, _mm512_alignr_epi32(v, prev, 15));
    _mm512_storeu_si512(heads + m, _mm512_maskz_compress_epi32(h, v));
    m += size_t(__builtin_popcount(h));
    head_masks[b] = h;
    prev = v;
    if (b == 3 && m > 48) return glibc_sinf_blocks(x, out, n, want_cos);  // distinct arguments: stop early
  }
  if (4 * m > 3 * n) return glibc_sinf_blocks(x, out, n, want_cos);
  glibc_sinf_blocks(heads, values + 1, m, want_cos);
  // Lane k of block b takes value[pos + (heads among lanes 0..k) - 1], pos counting the
  // heads of the blocks before: a lane before the block's first head takes value[pos - 1],
  // the last run of the previous block. (The second load may read past the m values; the
  // ranks never select those lanes.)
  const __m512i upto = _mm512_setr_epi32(1, 3, 7, 15, 31, 63, 127, 255, 511, 1023, 2047, 4095, 8191, 16383, 32767,
                                         65535);  // lanes 0..k
  float* const value = values + 1;
  values[0] = 0.0f;
  size_t pos = 0;
  for (size_t b = 0; b < blocks; ++b) {
    const size_t i = b * 16;
    const __mmask16 h = head_masks[b];
    const __m512i rank = _mm512_popcnt_epi32(_mm512_and_si512(_mm512_set1_epi32(h), upto));
    const __m512 r = _mm512_permutex2var_ps(_mm512_loadu_ps(value + pos - 1), rank, _mm512_loadu_ps(value + pos + 15));
    const __mmask16 valid = i + 16 <= n ? __mmask16(0xffff) : __mmask16((1u << (n - i)) - 1);
    _mm512_mask_storeu_ps(out + i, valid, r);
    pos += size_t(__builtin_popcount(h));
  }
}
#endif

ST_INLINE void glibc_sinf_array(const float* x, float* out, size_t n, bool want_cos) {
#if defined(__AVX512VPOPCNTDQ__)
  for (size_t start = 0; start < n; start += kRunPiece)
    glibc_sinf_runs(x + start, out + start, std::min(kRunPiece, n - start), want_cos);
#else
  glibc_sinf_blocks(x, out, n, want_cos);
#endif
}
#pragma GCC diagnostic pop
#else
// Without AVX-512 DQ there is no vector conversion between int64 and double, and GCC's
// generic one goes lane by lane through the scalar unit. These two are exact for integers
// below 2^51 in magnitude: adding 1.5 * 2^52 leaves a value's integer part in the low mantissa
// bits. (int64) y, truncating toward zero as the C cast does:
ST_INLINE V8l trunc_to_int_small(V8d y) {
  const V8d magic = splat(0x1.8p52);
  V8d r = (y + magic) - magic;  // nearest, ties to even
  r = vsel(vabs(r) > vabs(y), r - vcopysign(splat(1.0), y), r);
  return (V8l)(r + magic) - (V8l)magic;
}
ST_INLINE V8d int_to_double_small(V8l n) {
  const V8d magic = splat(0x1.8p52);
  return (V8d)(n + (V8l)magic) - magic;
}

// kInvPio4[idx + offset] per lane, idx in [0, 16).
template <int Offset>
ST_INLINE V8u inv_pio4_at(V8u idx) {
#if defined(__AVX512F__)
  static constexpr auto table = [] {
    struct { uint64_t v[16]; } t{};
    for (int i = 0; i < 16; ++i) t.v[i] = glibc::kInvPio4[i + Offset];
    return t;
  }();
  const __m512i lo = _mm512_loadu_si512(table.v), hi = _mm512_loadu_si512(table.v + 8);
  return (V8u)_mm512_permutex2var_epi64(lo, (__m512i)idx, hi);
#else
  V8u r;
  for (int k = 0; k < 8; ++k) r[k] = glibc::kInvPio4[idx[k] + Offset];
  return r;
#endif
}

// sinf (want_cos false) or cosf of 8 floats, as glibc computes them.
ST_INLINE V8f glibc_sinf(V8f xf, bool want_cos) {
  const V8i bits = (V8i)xf;
  const V8i top = (V8i)(((V8ui)bits >> 20) & 0x7ff);  // glibc's abstop12
  const V8l medium = __builtin_convertvector(top < 0x42f, V8l);               // |x| < 120
  const V8d x = widen(xf);
  // |x| < 120: n = x * 2/pi rounded (via the scaled truncation glibc uses), r = x - n pi/2.
  // Below 0.75 (glibc's "|x| < pi/4" test) this gives n = 0 and r = x, its other branch.
  const V8l t = trunc_to_int_small(vsel(medium, x, splat(0.0)) * glibc::kHalfPiInvScaled);
  // (t + 0x800000) >> 24, arithmetic, as a logical shift of a value made positive (AVX2 has
  // no 64-bit arithmetic shift): |t| < 2^31.
  V8l n = (V8l)((V8u)(t + (0x800000 + (int64_t(1) << 40))) >> 24) - (int64_t(1) << 16);
  V8d r = vfma(-int_to_double_small(n), splat(glibc::kHalfPi), x);
  V8l q = n;  // quadrant for the signs; n's parity picks the polynomial
  const V8l large = ~medium & __builtin_convertvector(top < 0x7f8, V8l);  // finite, |x| >= 120
  if (any((V8i)__builtin_convertvector(large, V8i))) {
    // x * 2/pi modulo 4 as a 2.62 fixed-point number, from 96 bits of 2/pi aligned to x's
    // exponent (glibc's reduce_large).
    const V8u xi = __builtin_convertvector((V8ui)bits, V8u);
    const V8u idx = (xi >> 26) & 15;
    const V8u m = ((xi & 0x7fffff) | 0x800000) << ((xi >> 23) & 7);
    V8u fixed = ((m * inv_pio4_at<8>(idx)) >> 32) | ((m * inv_pio4_at<0>(idx)) << 32);
    fixed += m * inv_pio4_at<4>(idx);
    const V8u rounded = fixed + (uint64_t(1) << 61);
    const V8u nl = rounded >> 62;
    fixed -= rounded & 0xc000000000000000ull;
    const V8d rl = __builtin_convertvector((V8l)fixed, V8d) * glibc::kPiScaled;
    r = vsel(large, rl, r);
    n = large ? (V8l)nl : n;
    q = large ? (V8l)(nl + (xi >> 31)) : q;
  }
  const V8d x2 = r * r;
  // sin(r) times glibc's sign[q & 3] = {1, -1, -1, 1} (a multiply by +-1: exact).
  const V8d xs = (V8d)((V8l)r ^ (((q ^ (q >> 1)) & 1) << 63));
  const V8d x3 = x2 * xs, x7 = x2 * x3;
  const V8d sin_poly = vfma(vfma(x2, splat(glibc::kS3), splat(glibc::kS2)), x7, vfma(x3, splat(glibc::kS1), xs));
  const V8d x4 = x2 * x2, x6 = x2 * x4;
  V8d cos_poly = vfma(vfma(x2, splat(glibc::kC4), splat(glibc::kC3)), x6,
                      vfma(x4, splat(glibc::kC2), vfma(x2, splat(glibc::kC1), splat(glibc::kC0))));
  // For q & 2 glibc uses its second table, the cosine coefficients negated: under
  // round-to-nearest that is exactly the negated polynomial (never zero).
  cos_poly = (V8d)((V8l)cos_poly ^ ((q & 2) << 62));
  const V8l odd = (n & 1) != 0;
  V8f res = narrow(want_cos ? vsel(odd, sin_poly, cos_poly) : vsel(odd, cos_poly, sin_poly));
  // |x| < 2^-12: x itself (sin) or 1 (cos); Inf and NaN: NaN.
  const V8i tiny = top < 0x398, finite = top < 0x7f8;
  res = tiny ? (want_cos ? V8f{} + 1.0f : xf) : res;
  return finite ? res : xf - xf;
}

ST_INLINE void glibc_sinf_blocks(const float* x, float* out, size_t n, bool want_cos) {
  size_t i = 0;
  for (; i + 8 <= n; i += 8) {  // whole vectors: fixed-size copies are plain vector moves
    V8f v;
    std::memcpy(&v, x + i, sizeof v);
    v = glibc_sinf(v, want_cos);
    std::memcpy(out + i, &v, sizeof v);
  }
  if (i < n) {
    V8f v{};
    std::memcpy(&v, x + i, (n - i) * sizeof(float));
    v = glibc_sinf(v, want_cos);
    std::memcpy(out + i, &v, (n - i) * sizeof(float));
  }
}

// The runs of repeated arguments that sine hashes give (see glibc_sinf_runs above), without
// AVX-512's compress and popcount: a branch-free scalar pass writes each run head once and
// each lane's rank, the heads are evaluated as a dense array, and each lane reads its run's
// value back. Where that cost, an emulated double-precision sine costs several times more,
// so it pays from a few lanes per run on; pieces of mostly distinct arguments go direct.
constexpr size_t kRunPiece = 256;

ST_INLINE void glibc_sinf_runs(const float* x, float* out, size_t n, bool want_cos) {
  alignas(32) float heads[kRunPiece], values[kRunPiece];
  uint16_t rank[kRunPiece];
  uint32_t prev;
  std::memcpy(&prev, x, 4);
  prev = ~prev;  // lane 0 is a head
  size_t m = 0;
  for (size_t i = 0; i < n; ++i) {
    uint32_t bits;
    std::memcpy(&bits, x + i, 4);
    heads[m] = x[i];  // a lane that is not a head writes the next free slot: harmless
    m += bits != prev;
    rank[i] = uint16_t(m - 1);
    prev = bits;
    if (i == 63 && m > 48) return glibc_sinf_blocks(x, out, n, want_cos);  // distinct arguments: stop early
  }
  if (4 * m > 3 * n) return glibc_sinf_blocks(x, out, n, want_cos);
  glibc_sinf_blocks(heads, values, m, want_cos);
  for (size_t i = 0; i < n; ++i) out[i] = values[rank[i]];
}

ST_INLINE void glibc_sinf_array(const float* x, float* out, size_t n, bool want_cos) {
  for (size_t start = 0; start < n; start += kRunPiece)
    glibc_sinf_runs(x + start, out + start, std::min(kRunPiece, n - start), want_cos);
}
#endif

}  // namespace

void sin(const float* x, float* out, size_t n) { glibc_sinf_array(x, out, n, false); }
void cos(const float* x, float* out, size_t n) { glibc_sinf_array(x, out, n, true); }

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
        z = vclamp(z, 300.0);
        return narrow(exp_core(z));
      },
      [](V8f xf) { return not_below(xf, kInf); }, [](float v) { return std::exp(v); });
}

void exp2(const float* x, float* out, size_t n) {
  map1(
      x, out, n,
      [](V8f xf) {
        V8d z = widen(xf);
        z = vclamp(z, 400.0);
        // 2^z = 2^(k/16) e^((z - k/16) ln2): z - k/16 is exact (z is a float, |z - k/16| <=
        // 1/32), so the only error of the reduction is the product's rounding.
        const V8d shifted = shift_round(z * 16.0);
        return narrow(exp_finish(shifted, vfma(shifted - kShift, splat(-0.0625), z) * kLn2));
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
// No lane needs the C library. A lambda, not a function: map1 got a function pointer and
// called it for every block.
constexpr auto no_lanes = [](V8f) { return V8i{}; };

void log(const float* x, float* out, size_t n) {
  map1(
      x, out, n, [](V8f xf) { return log_specials(xf, narrow(log_core(widen(log_domain(xf))))); }, no_lanes,
      [](float v) { return std::log(v); });
}

void log2(const float* x, float* out, size_t n) {
  map1(
      x, out, n,
      [](V8f xf) {
        const LogReduced p = log_reduce(widen(log_domain(xf)));
        return log_specials(xf, narrow(vfma(p.logc + log1p_reduced(p.r), splat(kLog2e), p.k)));
      },
      no_lanes, [](float v) { return std::log2(v); });
}

// Whether every lane is true.
ST_INLINE bool all(V8l m) {
#if defined(__AVX512F__)
  return _mm512_cmpeq_epi64_mask((__m512i)m, _mm512_set1_epi64(-1)) == 0xff;
#else
  int64_t w[8];
  std::memcpy(w, &m, sizeof w);
  return (w[0] & w[1] & w[2] & w[3] & w[4] & w[5] & w[6] & w[7]) == -1;
#endif
}

// x^n for integral n in [1, 64] (pow(x, 2.0), Fresnel's pow(., 5.0), specular exponents):
// square and multiply in double. A squaring doubles the relative error of its operand, so
// x^64 carries 63 roundings' worth and any n < 2^7 below 2^7 of them, 2^-46 relative:
// inside the 3e-13 budget of the header, in a fraction of log_core and exp_core's work.
// Overflow and underflow are those of the exact value: double's range holds every float
// power that is finite and not below half the smallest float denormal.
ST_INLINE V8d integral_pow(V8d x, V8d y) {
  const V8l n = __builtin_convertvector(y, V8l);
  V8d r = splat(1.0);
  for (int bit = 0; bit < 7; ++bit) {
    r = vsel((n & (int64_t(1) << bit)) != 0, r * x, r);
    x = x * x;
  }
  return r;
}

void pow(const float* x, const float* y, float* out, size_t n) {
  map2(
      x, y, out, n,
      [](V8f xf, V8f yf) {
        const V8d yd = widen(yf);
        V8f r;
        if (all((yd >= 1.0) & (yd <= 64.0) & (yd == vrint(yd)))) {
          r = narrow(integral_pow(widen(xf), yd));
        } else {
          const V8d z = vclamp(yd * log_core(widen(xf)), 300.0);
          r = narrow(exp_core(z));
        }
        // x = +0 (pow(max(dot(n, h), 0), gloss) gives many): +0 for y > 0, +Inf for y < 0,
        // 1 for y = 0, as the C library (NaN y goes to it).
        const V8f at_zero = yf > 0.0f ? V8f{} : (yf < 0.0f ? V8f{} + kInf : V8f{} + 1.0f);
        return (V8i)xf == 0 ? at_zero : r;
      },
      [](V8f xf, V8f yf) {  // x not in [+0, inf), y not finite: two unsigned compares
        return (V8i)(((V8ui)xf > 0x7f7fffffu) | (((V8ui)yf & 0x7fffffffu) > 0x7f7fffffu));
      },
      [](float a, float b) { return std::pow(a, b); });
}

void atan(const float* x, float* out, size_t n) {
  map1(
      x, out, n,
      [](V8f xf) {
        // |x| >= 2^60 has atan pi/2 to double precision (and keeps Inf out of the quotient).
        V8d xd = widen(xf);
        return narrow(vcopysign(atan_quotient(vmin(vabs(xd), 0x1p60), splat(1.0)), xd));
      },
      [](V8f xf) { return is_nan(xf); }, [](float v) { return std::atan(v); });
}

void atan2(const float* y, const float* x, float* out, size_t n) {
  map2(
      y, x, out, n,
      [](V8f yf, V8f xf) {
        V8d yd = widen(yf), xd = widen(xf);
        V8d r = atan_quotient(vabs(yd), vabs(xd));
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
        // asin a = atan(a / sqrt(1 - a^2)), both factors of 1 - a^2 exact.
        V8d xd = widen(xf), a = vabs(xd);
        return narrow(vcopysign(atan_quotient(a, vsqrt((1.0 - a) * (1.0 + a))), xd));
      },
      [](V8f xf) { return not_below(xf, 1.0f); }, [](float v) { return std::asin(v); });
}

void acos(const float* x, float* out, size_t n) {
  map1(
      x, out, n,
      [](V8f xf) {
        // acos x = atan2(sqrt(1 - x^2), x): near x = 1 the root keeps its relative accuracy.
        V8d xd = widen(xf);
        const V8d r = atan_quotient(vsqrt((1.0 - xd) * (1.0 + xd)), vabs(xd));
        return narrow(vsel((V8l)xd < 0, kPi - r, r));  // sign bit: acos(-0) is pi/2 too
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

#if defined(__AVX512F__)
// sqrt of 16 floats without the square-root unit, bit-equal to vsqrtps for x in
// [2^-100, inf): from vrsqrt14ps (2^-14), one Newton step in Goldschmidt form takes
// g ~ sqrt x and h ~ 1/(2 sqrt x) to about an ulp; then g + (x - g^2) h, whose residual
// x - g^2 is exact in one fma, rounds correctly (Markstein's final correction). Checked for
// every float by vmath_test's DISABLED_SqrtNewtonHalfIsExactForEveryFloat (every 97th by
// default). Below 2^-100 the residual would underflow: those lanes, zeros, negatives, Inf
// and NaN take vsqrtps (the `ok` mask).
ST_INLINE __m512 sqrt_newton(__m512 x) {
  const __m512 y = _mm512_maskz_rsqrt14_ps(0xffff, x);  // maskz: no "undefined" source
  __m512 g = _mm512_mul_ps(x, y), h = _mm512_mul_ps(_mm512_set1_ps(0.5f), y);
  const __m512 r = _mm512_fnmadd_ps(g, h, _mm512_set1_ps(0.5f));
  g = _mm512_fmadd_ps(g, r, g);
  h = _mm512_fmadd_ps(h, r, h);
  const __m512 d = _mm512_fnmadd_ps(g, g, x);
  const __m512 fast = _mm512_fmadd_ps(d, h, g);
  const __m512i lo = _mm512_set1_epi32(0x0d800000);  // 2^-100
  const __mmask16 ok = _mm512_cmplt_epu32_mask(_mm512_sub_epi32(_mm512_castps_si512(x), lo),
                                               _mm512_sub_epi32(_mm512_set1_epi32(0x7f800000), lo));
  return ok == 0xffff ? fast : _mm512_mask_sqrt_ps(fast, ~ok, x);
}
#endif

void sqrt(const float* x, float* out, size_t n) {
  size_t i = 0;
#if defined(__AVX512F__)
  // Of each 32 lanes, 16 through sqrt_newton on the FMA ports and 16 through vsqrtps: the
  // FMA ports and the sqrt unit work side by side.
  for (; i + 32 <= n; i += 32) {
    const __m512 a = _mm512_loadu_ps(x + i), b = _mm512_loadu_ps(x + i + 16);
    _mm512_storeu_ps(out + i, sqrt_newton(a));
    _mm512_storeu_ps(out + i + 16, _mm512_maskz_sqrt_ps(0xffff, b));
  }
  for (; i + 16 <= n; i += 16) _mm512_storeu_ps(out + i, _mm512_maskz_sqrt_ps(0xffff, _mm512_loadu_ps(x + i)));
#endif
  for (; i < n; ++i) out[i] = std::sqrt(x[i]);
}

#if defined(__AVX512F__)
// 1.0f / s for 16 floats without the divider, bit-equal to vdivps: from vrcp14ps (2^-14),
// one Newton step y + y (1 - s y) to about an ulp, then the same correction again, whose
// residual 1 - s y is exact in one fma, rounds correctly except where s's mantissa is all
// ones (Markstein's exception: there the step lands on the power of two below). Those lanes,
// s outside [2^-126, 2^126) (zeros, Inf, NaN, where 1/s or the residual leave the normal
// range) and negatives take vdivps. Checked for every s = sqrtf(x) with x = s^2 (s^2 normal)
// and its neighbour by vmath_test's DISABLED_ReciprocalNewtonIsExactForEveryFloat (every
// 97th s by default, every all-ones mantissa always).
ST_INLINE __m512 reciprocal_newton(__m512 s) {
  const __m512 one = _mm512_set1_ps(1.0f);
  __m512 y = _mm512_maskz_rcp14_ps(0xffff, s);  // maskz: no "undefined" source
  y = _mm512_fmadd_ps(y, _mm512_fnmadd_ps(s, y, one), y);
  y = _mm512_fmadd_ps(y, _mm512_fnmadd_ps(s, y, one), y);
  const __m512i bits = _mm512_castps_si512(s), lo = _mm512_set1_epi32(0x00800000);  // 2^-126
  const __mmask16 ok =
      _mm512_cmplt_epu32_mask(_mm512_sub_epi32(bits, lo), _mm512_sub_epi32(_mm512_set1_epi32(0x7f000000), lo)) &
      _mm512_cmpneq_epi32_mask(_mm512_and_si512(bits, _mm512_set1_epi32(0x7fffff)), _mm512_set1_epi32(0x7fffff));
  return ok == 0xffff ? y : _mm512_mask_div_ps(y, ~ok, one, s);
}
#endif

void inversesqrt(const float* x, float* out, size_t n) {
  size_t i = 0;
#if defined(__AVX512F__)
  // The reciprocal on the FMA ports (the divider would serve both otherwise), and of each 32
  // lanes 16 square roots there too (sqrt_newton), 16 by vsqrtps beside them.
  for (; i + 32 <= n; i += 32) {
    const __m512 a = _mm512_loadu_ps(x + i), b = _mm512_loadu_ps(x + i + 16);
    _mm512_storeu_ps(out + i, reciprocal_newton(sqrt_newton(a)));
    _mm512_storeu_ps(out + i + 16, reciprocal_newton(_mm512_maskz_sqrt_ps(0xffff, b)));
  }
  for (; i + 16 <= n; i += 16)
    _mm512_storeu_ps(out + i, reciprocal_newton(_mm512_maskz_sqrt_ps(0xffff, _mm512_loadu_ps(x + i))));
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
    case Op::Sin:  // glibc's own algorithm, see glibc_sinf()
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
