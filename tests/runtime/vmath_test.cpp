// Dense sweeps of every vectorised math kernel against the C library: the documented
// bounds of runtime/vmath.h are asserted here.
#include "runtime/vmath.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

namespace st {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Distance in representable floats; NaN vs NaN is 0, NaN vs number is "infinite", and
// zeros of different sign count as 1 apart so that signed zeros are checked too.
int64_t ulp_distance(float a, float b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b) ? 0 : INT64_MAX;
  if (a == 0 && b == 0) return std::signbit(a) == std::signbit(b) ? 0 : 1;
  auto ordered = [](float v) {
    int64_t i = std::bit_cast<int32_t>(v);
    return i < 0 ? int64_t(INT32_MIN) - i : i;
  };
  int64_t d = ordered(a) - ordered(b);
  return d < 0 ? -d : d;
}

// Every 4099th bit pattern (both signs: all binades, denormals, ±Inf, NaNs) plus a
// dense uniform sweep of [lo, hi] and the usual special values.
constexpr size_t kBitPatterns = 0x100000000ull / 4099 + 1;
constexpr int kDense = 400000;
std::vector<float> sweep(float lo, float hi, int dense = kDense) {
  std::vector<float> v;
  for (uint64_t b = 0; b <= 0xffffffffull; b += 4099) v.push_back(std::bit_cast<float>(uint32_t(b)));
  for (int i = 0; i <= dense; ++i) v.push_back(lo + (hi - lo) * float(i) / float(dense));
  for (float s : {0.0f, -0.0f, 1.0f, -1.0f, 0.5f, -0.5f, 2.0f, kInf, -kInf, kNaN, -kNaN, 1e-45f, -1e-45f,
                  1e-38f, 1e30f, -1e30f, 1048575.9f, 1048576.0f, 88.7f, 88.8f, -87.3f, -103.9f, -104.0f,
                  3.1415927f, 1.5707964f, 0.9999999f, 1.0000001f, -0.9999999f, 127.99f, 128.0f, -149.0f,
                  -150.0f, 3.4028235e38f, -3.4028235e38f})
    v.push_back(s);
  return v;
}

struct Stats {
  int64_t max_vs_libm = 0, max_vs_double = 0;
  size_t n = 0, exact_vs_double = 0;  // counted over the dense uniform part of the sweep
  float worst_x = 0;
};

void check_unary(Op op, vm::UnaryKernel kernel, float (*libm)(float), double (*libm_double)(double),
                 const std::vector<float>& xs) {
  std::vector<float> out(xs.size());
  kernel(xs.data(), out.data(), xs.size());
  Stats s;
  for (size_t i = 0; i < xs.size(); ++i) {
    float ref = libm(xs[i]);
    float refd = static_cast<float>(libm_double(static_cast<double>(xs[i])));
    int64_t d = ulp_distance(out[i], ref);
    if (d > s.max_vs_libm) s.max_vs_libm = d, s.worst_x = xs[i];
    int64_t dd = ulp_distance(out[i], refd);
    s.max_vs_double = std::max(s.max_vs_double, dd);
    if (i >= kBitPatterns && i < kBitPatterns + kDense) {
      s.exact_vs_double += dd == 0;
      ++s.n;
    }
  }
  EXPECT_LE(s.max_vs_libm, vm::ulp_bound_vs_libm(op))
      << op_name(op) << " worst at x=" << s.worst_x << " (" << std::hexfloat << s.worst_x << ")";
  EXPECT_LE(s.max_vs_double, 1) << op_name(op) << " vs the correctly rounded double result";
  // The "correctly rounded in practice" claim, in the main domain: nearly every lane.
  // (sin and cos follow glibc instead, which is not correctly rounded on ~1% of lanes.)
  if (vm::ulp_bound_vs_libm(op) > 0) {
    EXPECT_GE(double(s.exact_vs_double), 0.999 * double(s.n)) << op_name(op);
  }
  // In place gives the same bits.
  std::vector<float> inplace = xs;
  kernel(inplace.data(), inplace.data(), inplace.size());
  for (size_t i = 0; i < xs.size(); ++i) ASSERT_EQ(ulp_distance(inplace[i], out[i]), 0) << op_name(op);
}

#define ST_UNARY_CASE(OP, FN, LO, HI)                                                              \
  TEST(VmathTest, OP) {                                                                            \
    check_unary(Op::OP, vm::unary_kernel(Op::OP), [](float x) { return std::FN(x); },              \
                [](double x) { return std::FN(x); }, sweep(LO, HI));                               \
  }

ST_UNARY_CASE(Sin, sin, -100.0f, 100.0f)
ST_UNARY_CASE(Cos, cos, -100.0f, 100.0f)
ST_UNARY_CASE(Tan, tan, -10.0f, 10.0f)
ST_UNARY_CASE(Asin, asin, -1.0f, 1.0f)
ST_UNARY_CASE(Acos, acos, -1.0f, 1.0f)
ST_UNARY_CASE(Atan, atan, -20.0f, 20.0f)
ST_UNARY_CASE(Sinh, sinh, -10.0f, 10.0f)
ST_UNARY_CASE(Cosh, cosh, -10.0f, 10.0f)
ST_UNARY_CASE(Tanh, tanh, -5.0f, 5.0f)
ST_UNARY_CASE(Asinh, asinh, -10.0f, 10.0f)
ST_UNARY_CASE(Acosh, acosh, 1.0f, 10.0f)
ST_UNARY_CASE(Atanh, atanh, -1.0f, 1.0f)
ST_UNARY_CASE(Exp, exp, -90.0f, 90.0f)
ST_UNARY_CASE(Exp2, exp2, -130.0f, 130.0f)
ST_UNARY_CASE(Log, log, 0.0f, 4.0f)
ST_UNARY_CASE(Log2, log2, 0.0f, 4.0f)

// Sine hashes feed sin arguments up to ~1e5 (lattice coordinates times 127.1, 311.7);
// there the result must still be glibc's, bit for bit.
TEST(VmathTest, SinAndCosEqualGlibcOverHashSizedArguments) {
  std::vector<float> xs;
  for (int i = 0; i <= 1000000; ++i) xs.push_back(-1e5f + 2e5f * float(i) / 1000000.0f);
  for (int cx = -150; cx <= 150; ++cx)
    for (int cy = -150; cy <= 150; ++cy) xs.push_back(float(cx) * 127.1f + float(cy) * 311.7f);
  // Runs of one argument, as lattice cells give them (the kernels evaluate a run once).
  for (int cell = 0; cell < 20000; ++cell)
    for (int k = 0; k <= cell % 29; ++k) xs.push_back(float(cell - 10000) * 127.1f + float(cell % 7) * 311.7f);
  for (float v : {-0.0f, 0.0f, -0.0f, 1e-40f, -1e-40f})
    for (int k = 0; k < 24; ++k) xs.push_back(v);  // runs keep signed zeros
  std::vector<float> s(xs.size()), c(xs.size());
  vm::sin(xs.data(), s.data(), xs.size());
  vm::cos(xs.data(), c.data(), xs.size());
  for (size_t i = 0; i < xs.size(); ++i) {
    ASSERT_EQ(std::bit_cast<uint32_t>(s[i]), std::bit_cast<uint32_t>(std::sin(xs[i]))) << std::hexfloat << xs[i];
    ASSERT_EQ(std::bit_cast<uint32_t>(c[i]), std::bit_cast<uint32_t>(std::cos(xs[i]))) << std::hexfloat << xs[i];
  }
}

// The run compression (each run of equal arguments evaluated once) against glibc for every
// array length up to 600: runs of 1 to 40 lanes, so pieces of 256 lanes, 16-lane blocks
// and tails split runs everywhere, mixed with stretches of distinct arguments (the direct
// path), NaNs and signed zeros.
TEST(VmathTest, SinAndCosOfRunsEqualGlibcForEveryLength) {
  uint32_t state = 12345;
  auto next = [&] { return state = state * 1664525u + 1013904223u; };
  for (size_t n = 1; n <= 600; ++n) {
    std::vector<float> xs;
    while (xs.size() < n) {
      const uint32_t kind = next() % 8;
      const float v = kind == 0 ? kNaN : kind == 1 ? ((next() & 1) ? 0.0f : -0.0f) : float(int(next() % 20000) - 10000) * 127.1f;
      const size_t run = kind == 7 ? 1 : 1 + next() % 40;
      for (size_t k = 0; k < run && xs.size() < n; ++k) xs.push_back(kind == 7 ? float(next() % 100000) * 0.37f : v);
    }
    std::vector<float> s(n), c(n);
    vm::sin(xs.data(), s.data(), n);
    vm::cos(xs.data(), c.data(), n);
    for (size_t i = 0; i < n; ++i) {
      ASSERT_EQ(ulp_distance(s[i], std::sin(xs[i])), 0) << n << " " << i << " " << std::hexfloat << xs[i];
      ASSERT_EQ(ulp_distance(c[i], std::cos(xs[i])), 0) << n << " " << i << " " << std::hexfloat << xs[i];
      if (!std::isnan(xs[i])) {
        ASSERT_EQ(std::bit_cast<uint32_t>(s[i]), std::bit_cast<uint32_t>(std::sin(xs[i])));
      }
    }
  }
}

// Every float (a long run, so disabled): the check behind vmath.h's "all 2^32 floats". Run with
// --gtest_also_run_disabled_tests --gtest_filter='*EveryFloat*' after touching sin/cos or
// on another C library.
TEST(VmathTest, DISABLED_SinAndCosEqualGlibcForEveryFloat) {
  constexpr size_t kBlock = 4096;
  std::vector<float> xs(kBlock), s(kBlock), c(kBlock);
  size_t mismatches = 0;
  for (uint64_t first = 0; first <= 0xffffffffull; first += kBlock) {
    for (size_t i = 0; i < kBlock; ++i) xs[i] = std::bit_cast<float>(uint32_t(first + i));
    vm::sin(xs.data(), s.data(), kBlock);
    vm::cos(xs.data(), c.data(), kBlock);
    for (size_t i = 0; i < kBlock; ++i) {
      const bool ok = ulp_distance(s[i], std::sin(xs[i])) == 0 && ulp_distance(c[i], std::cos(xs[i])) == 0;
      if (!ok && mismatches++ < 5) ADD_FAILURE() << "x = " << std::hexfloat << xs[i];
    }
  }
  EXPECT_EQ(mismatches, 0u);
}

TEST(VmathTest, SqrtAndInverseSqrtAreExact) {
  std::vector<float> xs = sweep(0.0f, 100.0f);
  std::vector<float> a(xs.size()), b(xs.size());
  vm::sqrt(xs.data(), a.data(), xs.size());
  vm::inversesqrt(xs.data(), b.data(), xs.size());
  for (size_t i = 0; i < xs.size(); ++i) {
    ASSERT_EQ(ulp_distance(a[i], std::sqrt(xs[i])), 0) << xs[i];
    ASSERT_EQ(ulp_distance(b[i], 1.0f / std::sqrt(xs[i])), 0) << xs[i];
  }
}

// vm::sqrt computes half of each 32 lanes by Newton steps (sqrt_newton in vmath.cpp), the
// other half with vsqrtps: both halves must equal sqrtf. Every `stride`-th float from `first`
// on goes through each half (the kernel runs on the array as is and shifted by 16 lanes).
size_t sqrt_mismatches(uint64_t stride) {
  constexpr size_t kBlock = 4096;
  std::vector<float> xs(kBlock + 16), out(kBlock + 16);
  size_t bad = 0;
  for (uint64_t first = 0; first <= 0xffffffffull; first += kBlock * stride) {
    for (size_t i = 0; i < kBlock; ++i) xs[i + 16] = std::bit_cast<float>(uint32_t(first + i * stride));
    for (size_t shift : {size_t(0), size_t(16)}) {
      vm::sqrt(xs.data() + shift, out.data() + shift, kBlock + 16 - shift);
      for (size_t i = 0; i < kBlock; ++i)
        if (ulp_distance(out[i + 16], std::sqrt(xs[i + 16])) != 0 && bad++ < 5)
          ADD_FAILURE() << "sqrt(" << std::hexfloat << xs[i + 16] << ") = " << out[i + 16];
    }
  }
  return bad;
}
TEST(VmathTest, SqrtNewtonHalfIsExactOnEvery97thFloat) { EXPECT_EQ(sqrt_mismatches(97), 0u); }
// Every float through both halves (slow, so disabled): after touching vm::sqrt, or on another CPU
// (vrsqrt14ps' values are the implementation's, within 2^-14).
TEST(VmathTest, DISABLED_SqrtNewtonHalfIsExactForEveryFloat) { EXPECT_EQ(sqrt_mismatches(1), 0u); }

// vm::inversesqrt takes 1/s by Newton steps (reciprocal_newton in vmath.cpp): x = s^2 and the
// float above it, for every `stride`-th float s >= 0, must give 1.0f / sqrtf(x). (sqrtf(s^2)
// is s where s^2 is normal, so the reciprocal sees every s a square root gives.)
size_t inversesqrt_mismatches(uint64_t stride) {
  std::vector<float> xs, out;
  size_t bad = 0;
  auto flush = [&] {
    out.resize(xs.size());
    vm::inversesqrt(xs.data(), out.data(), xs.size());
    for (size_t i = 0; i < xs.size(); ++i)
      if (ulp_distance(out[i], 1.0f / std::sqrt(xs[i])) != 0 && bad++ < 5)
        ADD_FAILURE() << "inversesqrt(" << std::hexfloat << xs[i] << ") = " << out[i];
    xs.clear();
  };
  for (uint64_t b = 0; b < 0x7f800000ull; b += stride) {
    const float s = std::bit_cast<float>(uint32_t(b));
    const float x = s * s;  // sqrtf(x) is s, or a neighbour of s where s * s rounded
    xs.push_back(x);
    xs.push_back(std::nextafter(x, kInf));
    if (xs.size() >= 8192) flush();
  }
  for (float v : {0.0f, -0.0f, -1.0f, kInf, -kInf, kNaN, 1e-45f, 3.4028235e38f}) xs.push_back(v);
  flush();
  return bad;
}
// Every s with an all-ones mantissa (Markstein's exception), then a stride.
TEST(VmathTest, ReciprocalNewtonIsExactOnAllOnesMantissasAndEvery97thFloat) {
  std::vector<float> xs, out;
  for (uint32_t e = 0; e < 255; ++e) {
    const float s = std::bit_cast<float>((e << 23) | 0x7fffffu);
    for (float x : {s * s, std::nextafter(s * s, kInf), std::nextafter(s * s, 0.0f)}) xs.push_back(x);
  }
  out.resize(xs.size());
  vm::inversesqrt(xs.data(), out.data(), xs.size());
  for (size_t i = 0; i < xs.size(); ++i)
    ASSERT_EQ(ulp_distance(out[i], 1.0f / std::sqrt(xs[i])), 0) << std::hexfloat << xs[i];
  EXPECT_EQ(inversesqrt_mismatches(97), 0u);
}
TEST(VmathTest, DISABLED_ReciprocalNewtonIsExactForEveryFloat) { EXPECT_EQ(inversesqrt_mismatches(1), 0u); }

TEST(VmathTest, HugeAndSpecialArgumentsFollowTheCLibrary) {
  std::vector<float> xs = {1e30f, -1e30f, 3e38f, 1048576.0f, kInf, -kInf, kNaN};
  std::vector<float> out(xs.size());
  vm::sin(xs.data(), out.data(), xs.size());
  for (size_t i = 0; i < xs.size(); ++i) EXPECT_EQ(ulp_distance(out[i], std::sin(xs[i])), 0) << xs[i];
  EXPECT_TRUE(std::isnan(out[4]));
  float neg[2] = {-1.0f, 0.0f}, lg[2];
  vm::log(neg, lg, 2);
  EXPECT_TRUE(std::isnan(lg[0]));
  EXPECT_EQ(lg[1], -kInf);
}

void check_binary(Op op, float (*libm)(float, float), double (*libm_double)(double, double),
                  const std::vector<float>& as, const std::vector<float>& bs) {
  std::vector<float> a, b;
  for (float x : as)
    for (float y : bs) a.push_back(x), b.push_back(y);
  std::vector<float> out(a.size());
  vm::binary_kernel(op)(a.data(), b.data(), out.data(), a.size());
  int64_t worst = 0, worst_d = 0;
  size_t exact = 0;
  float wa = 0, wb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    int64_t d = ulp_distance(out[i], libm(a[i], b[i]));
    if (d > worst) worst = d, wa = a[i], wb = b[i];
    int64_t dd = ulp_distance(out[i], static_cast<float>(libm_double(a[i], b[i])));
    worst_d = std::max(worst_d, dd);
    exact += dd == 0;
  }
  EXPECT_LE(worst, vm::ulp_bound_vs_libm(op)) << op_name(op) << "(" << wa << ", " << wb << ")";
  EXPECT_LE(worst_d, 1) << op_name(op);
  EXPECT_GE(double(exact), 0.999 * double(a.size())) << op_name(op);
}

std::vector<float> grid(float lo, float hi, int n, bool specials) {
  std::vector<float> v;
  for (int i = 0; i <= n; ++i) v.push_back(lo + (hi - lo) * float(i) / float(n));
  if (specials)
    for (float s : {0.0f, -0.0f, 1.0f, -1.0f, 2.0f, -2.0f, 0.5f, 3.0f, -3.0f, kInf, -kInf, kNaN, 1e-40f, 1e30f,
                    -1e30f, 1e-30f})
      v.push_back(s);
  return v;
}

TEST(VmathTest, Pow) {
  check_binary(Op::Pow, [](float x, float y) { return std::pow(x, y); },
               [](double x, double y) { return std::pow(x, y); }, grid(-4.0f, 40.0f, 1500, true),
               grid(-30.0f, 30.0f, 600, true));
}

// The domains the table-driven log and exp see in pow: x in (0, 4) and y in [-64, 64]
// (specular exponents: every integer), x near 1 with large |y| (where y log x must keep
// log's relative accuracy), tiny and denormal x, results near overflow and underflow.
TEST(VmathTest, PowSpecularAndNearOne) {
  std::vector<float> ys = grid(-64.0f, 64.0f, 512, true);
  for (int k = -64; k <= 64; ++k) ys.push_back(float(k));
  check_binary(Op::Pow, [](float x, float y) { return std::pow(x, y); },
               [](double x, double y) { return std::pow(x, y); }, grid(0.0f, 4.0f, 2000, false), ys);
  std::vector<float> near_one, big_y;
  for (int k = -3000; k <= 3000; ++k) near_one.push_back(std::bit_cast<float>(std::bit_cast<int32_t>(1.0f) + k));
  for (float v : {0.9f, 0.95f, 0.99f, 0.999f, 1.001f, 1.01f, 1.05f, 1.1f}) near_one.push_back(v);
  for (float v : {1e3f, -1e3f, 1e4f, -1e4f, 1e5f, -1e5f, 1e6f, -1e6f, 3.3e6f, -7.7e6f, 1e7f, 1e8f})
    big_y.push_back(v);
  check_binary(Op::Pow, [](float x, float y) { return std::pow(x, y); },
               [](double x, double y) { return std::pow(x, y); }, near_one, big_y);
  std::vector<float> tiny = {1e-45f, 3e-42f, 1e-40f, 1.17549435e-38f, 1e-30f, 1e-10f, 3e38f, 1e20f};
  check_binary(Op::Pow, [](float x, float y) { return std::pow(x, y); },
               [](double x, double y) { return std::pow(x, y); }, tiny, grid(-4.0f, 4.0f, 800, true));
}

// Integral exponents 1..64 in every lane of a block take square and multiply
// (pow(x, 2.0), pow(spec, 32.0)): within the same bounds, underflow and overflow included.
TEST(VmathTest, PowIntegralExponents) {
  std::vector<float> xs = grid(0.0f, 4.0f, 3000, false);
  for (float x : {1e-30f, 1e-5f, 0.99999f, 1.00001f, 3.0f, 37.0f, 1e5f, 1e19f, 3e38f, 1e-40f}) xs.push_back(x);
  for (int k = 1; k <= 64; ++k)
    check_binary(Op::Pow, [](float x, float y) { return std::pow(x, y); },
                 [](double x, double y) { return std::pow(x, y); }, xs, {float(k)});
}

// pow at x = ±0 follows the C library for every y (+0 is done in the vector code).
TEST(VmathTest, PowAtZero) {
  std::vector<float> ys = grid(-5.0f, 5.0f, 40, true);
  check_binary(Op::Pow, [](float x, float y) { return std::pow(x, y); },
               [](double x, double y) { return std::pow(x, y); }, {0.0f, -0.0f}, ys);
}

// atan2 in all quadrants, on the axes (±0), and with huge or tiny ratios.
TEST(VmathTest, Atan2QuadrantsZerosAndExtremeRatios) {
  std::vector<float> v;
  for (float m : {0.0f, 1e-45f, 1e-40f, 1e-38f, 1e-20f, 1e-7f, 0.03f, 0.3f, 1.0f, 1.5f, 7.0f, 1e7f, 1e20f, 3.4e38f})
    v.push_back(m), v.push_back(-m);
  for (int k = -200; k <= 200; ++k) v.push_back(float(k) * 0.0137f);
  for (int k = 0; k <= 32; ++k) v.push_back(float(k) / 32.0f);  // ratios at the table's bin edges
  check_binary(Op::Atan2, [](float y, float x) { return std::atan2(y, x); },
               [](double y, double x) { return std::atan2(y, x); }, v, v);
}

TEST(VmathTest, Atan2) {
  check_binary(Op::Atan2, [](float y, float x) { return std::atan2(y, x); },
               [](double y, double x) { return std::atan2(y, x); }, grid(-50.0f, 50.0f, 1000, true),
               grid(-50.0f, 50.0f, 1000, true));
}

TEST(VmathTest, ExactRoundingFunctionsMatchTheCLibraryBitForBit) {
  std::vector<float> xs = sweep(-10.0f, 10.0f);
  for (float v : {0.5f, -0.5f, 1.5f, -1.5f, 2.5f, -2.5f, 0.49999997f, -0.49999997f, 8388607.5f, -8388607.5f,
                  8388608.0f, 16777215.0f})
    xs.push_back(v);
  for (float x : xs) {
    ASSERT_EQ(std::bit_cast<uint32_t>(vm::floor_exact(x)), std::bit_cast<uint32_t>(std::floor(x))) << x;
    ASSERT_EQ(std::bit_cast<uint32_t>(vm::ceil_exact(x)), std::bit_cast<uint32_t>(std::ceil(x))) << x;
    ASSERT_EQ(std::bit_cast<uint32_t>(vm::trunc_exact(x)), std::bit_cast<uint32_t>(std::trunc(x))) << x;
    ASSERT_EQ(std::bit_cast<uint32_t>(vm::round_exact(x)), std::bit_cast<uint32_t>(std::round(x))) << x;
    ASSERT_EQ(std::bit_cast<uint32_t>(vm::fract_exact(x)), std::bit_cast<uint32_t>(x - std::floor(x))) << x;
  }
}

}  // namespace
}  // namespace st
