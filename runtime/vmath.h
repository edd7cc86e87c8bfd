// Vectorised math for the executor: one array kernel per floating-point built-in.
//
// Accuracy contract (checked by tests/runtime/vmath_test.cpp over dense sweeps):
// - Exact ops (floor ceil trunc round roundEven fract sqrt inversesqrt, see the inline
//   element functions below) are bit-equal to the C library / to scalar_ops.cpp. (In the
//   AVX-512 build sqrt and inversesqrt take part of their lanes through Newton steps from
//   vrsqrt14/vrcp14 with a correctly rounding last step: checked for every float by
//   vmath_test's DISABLED_...ForEveryFloat, to rerun on another CPU, whose estimates may
//   differ within their 2^-14.)
// - Transcendental ops evaluate in double precision (argument reduction and series with
//   truncation error below 3e-13 relative; sin/cos see below) and round once to float, so
//   the result is within 0.5 ulp + 2^-17 ulp of the exact value: in practice the
//   correctly rounded float. Against glibc's float functions (themselves 0.5..2 ulp) the difference is
//   at most kUlpBoundVsLibm ulp; against the correctly rounded value at most 1 ulp.
// - sin and cos are bit-equal to glibc's sinf/cosf: they are glibc's algorithm (2.28 on),
//   transcribed op for op in vector form, with the fused multiply-adds of its FMA build
//   (see glibc_sinf in vmath.cpp). Sine hashes (fract(sin(x) * 43758.5453)) then agree
//   with the C library, and so with the reference interpreter, bit for bit. (Checked for
//   all 2^32 floats against glibc 2.36 by vmath_test's DISABLED_...ForEveryFloat, a long
//   run; the default tests sweep densely.)
// - Lanes outside a kernel's fast domain are recomputed with the C library's float
//   function, so NaN, ±Inf, poles and huge arguments behave exactly as glibc: e.g.
//   tan(1e30f) is glibc's exactly reduced value, pow(-8, 1/3) is NaN, asin(2) is NaN.
//   (log and log2 set their few special values, NaN / -Inf / +Inf, without the call.)
//   Fast domains: tan |x| < 2^20; exp/exp2/sinh/cosh/tanh/atan finite non-NaN;
//   log/log2 0 < x < inf; pow x in (0, inf) and y finite; asin/acos/atanh |x| < 1;
//   acosh 1 <= x < inf; asinh finite; atan2 both finite and not both zero.
// - Denormal inputs and outputs are handled (no flush to zero).
// Kernels may be called with out == x (in place).
#pragma once

#include <cmath>
#include <cstddef>

#include "compiler/ir.h"

namespace st::vm {

using UnaryKernel = void (*)(const float* x, float* out, size_t n);
using BinaryKernel = void (*)(const float* a, const float* b, float* out, size_t n);

void sin(const float* x, float* out, size_t n);
void cos(const float* x, float* out, size_t n);
void tan(const float* x, float* out, size_t n);
void asin(const float* x, float* out, size_t n);
void acos(const float* x, float* out, size_t n);
void atan(const float* x, float* out, size_t n);
void sinh(const float* x, float* out, size_t n);
void cosh(const float* x, float* out, size_t n);
void tanh(const float* x, float* out, size_t n);
void asinh(const float* x, float* out, size_t n);
void acosh(const float* x, float* out, size_t n);
void atanh(const float* x, float* out, size_t n);
void exp(const float* x, float* out, size_t n);
void exp2(const float* x, float* out, size_t n);
void log(const float* x, float* out, size_t n);
void log2(const float* x, float* out, size_t n);
void sqrt(const float* x, float* out, size_t n);         // exact (IEEE sqrt)
void inversesqrt(const float* x, float* out, size_t n);  // exact: 1.0f / sqrtf(x)
void pow(const float* x, const float* y, float* out, size_t n);
void atan2(const float* y, const float* x, float* out, size_t n);  // GLSL atan(y, x)

// The kernel for a float op (Sin ... Atanh, Exp ... Pow, Sqrt, InverseSqrt); null if
// `op` has no array kernel here.
UnaryKernel unary_kernel(Op op);
BinaryKernel binary_kernel(Op op);

// Largest difference, in ulp, from glibc's float function that the kernel of `op` is
// allowed (0 = bit-equal). Tests assert it; the executor's tests use it against the
// reference interpreter.
int ulp_bound_vs_libm(Op op);

// Exact element functions (scalar, branch-free, so that loops over them vectorise):
// bit-equal to the C library for every input, including -0, NaN and ±Inf.
// nearbyint vectorises (round-to-nearest-even insn); floorf/ceilf/truncf do not under
// -ftrapping-math, so they are derived from it exactly (|x| < 2^23 is integral+frac,
// larger |x| is already integral and nearbyint returns it unchanged).
inline float floor_exact(float x) {
  float t = std::nearbyint(x);
  return t > x ? t - 1.0f : t;
}
inline float ceil_exact(float x) {
  float t = std::nearbyint(x);
  return std::copysign(t < x ? t + 1.0f : t, x);  // ceil(-0.5) is -0
}
inline float trunc_exact(float x) {
  float a = std::fabs(x);
  float t = std::nearbyint(a);
  return std::copysign(t > a ? t - 1.0f : t, x);
}
// roundf: half away from zero.
inline float round_exact(float x) {
  float t = trunc_exact(x);
  float d = std::fabs(x - t);  // exact: both in the same binade or t == 0
  return d >= 0.5f ? t + std::copysign(1.0f, x) : t;
}
inline float fract_exact(float x) { return x - floor_exact(x); }

}  // namespace st::vm
