#include "runtime/exec_kernels.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>

#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include "runtime/vmath.h"

// The lane loops are L1-resident and simple: full 512-bit vectors (GCC prefers 256 on
// this -march) do twice the lanes per instruction.
#pragma GCC target("prefer-vector-width=512")

namespace st::exec {
namespace {

// --- loop shapes ----------------------------------------------------------------------
// Each shape handles vector and broadcast operands separately so that every loop body
// is plain lane-parallel code the compiler vectorises.

template <class R, class A, class F>
void unary(const KernelArgs& k) {
  const A* x = static_cast<const A*>(k.arg[0]);
  R* d = static_cast<R*>(k.dst);
  const size_t n = k.n;
  if (k.scalar[0]) {
    const R v = F::apply(x[0]);
    for (size_t i = 0; i < n; ++i) d[i] = v;
  } else {
    for (size_t i = 0; i < n; ++i) d[i] = F::apply(x[i]);
  }
}

template <class R, class A, class F>
void binary(const KernelArgs& k) {
  const A* a = static_cast<const A*>(k.arg[0]);
  const A* b = static_cast<const A*>(k.arg[1]);
  R* d = static_cast<R*>(k.dst);
  const size_t n = k.n;
  if (k.scalar[0] && k.scalar[1]) {
    const R v = F::apply(a[0], b[0]);
    for (size_t i = 0; i < n; ++i) d[i] = v;
  } else if (k.scalar[0]) {
    const A av = a[0];
    for (size_t i = 0; i < n; ++i) d[i] = F::apply(av, b[i]);
  } else if (k.scalar[1]) {
    const A bv = b[0];
    for (size_t i = 0; i < n; ++i) d[i] = F::apply(a[i], bv);
  } else {
    for (size_t i = 0; i < n; ++i) d[i] = F::apply(a[i], b[i]);
  }
}

// Bits-level select; the condition is a bool lane (non-zero = true).
void select_bits(const KernelArgs& k) {
  const uint32_t* c = static_cast<const uint32_t*>(k.arg[0]);
  const uint32_t* a = static_cast<const uint32_t*>(k.arg[1]);
  const uint32_t* b = static_cast<const uint32_t*>(k.arg[2]);
  uint32_t* d = static_cast<uint32_t*>(k.dst);
  const size_t n = k.n;
  if (k.scalar[0]) {
    const bool take_a = c[0] != 0;
    const uint32_t* src = take_a ? a : b;
    if (take_a ? k.scalar[1] : k.scalar[2]) {
      for (size_t i = 0; i < n; ++i) d[i] = src[0];
    } else {
      std::memcpy(d, src, n * sizeof(uint32_t));
    }
    return;
  }
  if (k.scalar[1] && k.scalar[2]) {
    const uint32_t av = a[0], bv = b[0];
    for (size_t i = 0; i < n; ++i) d[i] = c[i] != 0 ? av : bv;
  } else if (k.scalar[1]) {
    const uint32_t av = a[0];
    for (size_t i = 0; i < n; ++i) d[i] = c[i] != 0 ? av : b[i];
  } else if (k.scalar[2]) {
    const uint32_t bv = b[0];
    for (size_t i = 0; i < n; ++i) d[i] = c[i] != 0 ? a[i] : bv;
  } else {
    for (size_t i = 0; i < n; ++i) d[i] = c[i] != 0 ? a[i] : b[i];
  }
}

// Select whose result shares the slot of its 'false' operand (dst == arg[2]): only the
// lanes whose condition holds are written, so a chunk where it holds nowhere needs no
// work at all (the plan skips the call then) and one where it holds on few lanes little.
void select_into(const KernelArgs& k) {
  const uint32_t* c = static_cast<const uint32_t*>(k.arg[0]);
  const uint32_t* a = static_cast<const uint32_t*>(k.arg[1]);
  uint32_t* d = static_cast<uint32_t*>(k.dst);
  const size_t n = k.n;
  size_t i = 0;
#if defined(__AVX512F__)
  const __m512i av = _mm512_set1_epi32(int(a[0]));
  for (; i + 16 <= n; i += 16) {
    const __m512i cv = _mm512_loadu_si512(c + i);
    const __mmask16 m = _mm512_test_epi32_mask(cv, cv);  // no branch on m: mixed chunks
    _mm512_mask_storeu_epi32(d + i, m, k.scalar[1] ? av : _mm512_maskz_loadu_epi32(m, a + i));
  }
#elif defined(__AVX2__)
  // Without mask registers: a blend into the destination's own lanes (its 'false' values).
  const __m256i av = _mm256_set1_epi32(int(a[0]));
  for (; i + 8 <= n; i += 8) {
    const __m256i cv = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(c + i));
    const __m256i keep = _mm256_cmpeq_epi32(cv, _mm256_setzero_si256());
    const __m256i take = k.scalar[1] ? av : _mm256_loadu_si256(reinterpret_cast<const __m256i*>(a + i));
    const __m256i old = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(d + i));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(d + i), _mm256_blendv_epi8(take, old, keep));
  }
#endif
  for (; i < n; ++i)
    if (c[i] != 0) d[i] = a[k.scalar[1] ? 0 : i];
}

void copy_bits(const KernelArgs& k) {
  uint32_t* d = static_cast<uint32_t*>(k.dst);
  const uint32_t* x = static_cast<const uint32_t*>(k.arg[0]);
  if (k.scalar[0]) {
    for (size_t i = 0; i < k.n; ++i) d[i] = x[0];
  } else {
    std::memcpy(d, x, k.n * sizeof(uint32_t));
  }
}

// floatBitsToInt & co. The NaN an op returns when NaNs meet depends on operand order,
// which the compiler may swap, so NaN payloads are not reproducible; every NaN becomes
// the one quiet NaN here, where they would otherwise become visible integers.
struct FloatBits {
  static uint32_t apply(float x) { return x != x ? 0x7fc00000u : std::bit_cast<uint32_t>(x); }
};

// Operand i as n lanes: the lanes themselves, or the scalar broadcast into scratch.
const float* lanes(const KernelArgs& k, int i) {
  const float* p = static_cast<const float*>(k.arg[i]);
  if (!k.scalar[i]) return p;
  float* s = k.scratch + static_cast<size_t>(i) * k.n;
  for (size_t j = 0; j < k.n; ++j) s[j] = p[0];
  return s;
}

template <vm::UnaryKernel Fn>
void vm_unary(const KernelArgs& k) {
  Fn(lanes(k, 0), static_cast<float*>(k.dst), k.n);
}
template <vm::BinaryKernel Fn>
void vm_binary(const KernelArgs& k) {
  Fn(lanes(k, 0), lanes(k, 1), static_cast<float*>(k.dst), k.n);
}

void texture(const KernelArgs& k) {
  float* d = static_cast<float*>(k.dst);
  if (!k.textures) {
    std::memset(d, 0, k.n * sizeof(float));
    return;
  }
  if (texture_fetches(k.imm))
    k.textures->fetch(texture_channel(k.imm), texture_component(k.imm), lanes(k, 0), lanes(k, 1), lanes(k, 2), k.n, d);
  else
    k.textures->sample(texture_channel(k.imm), texture_component(k.imm), lanes(k, 0), lanes(k, 1), lanes(k, 2), k.n,
                       d);
}

// --- lane functions (scalar semantics of scalar_ops.cpp) --------------------------------

// clang-format off
#define ST_F1(NAME, EXPR) struct NAME { template <class T> static auto apply(T x) { return EXPR; } };
#define ST_F2(NAME, EXPR) struct NAME { template <class T> static auto apply(T x, T y) { return EXPR; } };
// clang-format on

ST_F2(FAdd, x + y)
ST_F2(FSub, x - y)
ST_F2(FMul, x * y)
ST_F2(FDiv, x / y)
// GLSL mod written as in scalar_ops.cpp so that the compiler treats both alike (it
// may contract y * floor(x / y) into the subtraction; see the report on fp-contract).
struct FMod {
  static float apply(float x, float y) {
    float q = x / y;
    float fl = vm::floor_exact(q);
    float prod = y * fl;
    return x - prod;
  }
};
ST_F2(Min, y < x ? y : x)
ST_F2(Max, x < y ? y : x)
ST_F1(FNeg, -x)
ST_F1(FAbs, std::fabs(x))
ST_F1(FSign, x > 0.0f ? 1.0f : (x < 0.0f ? -1.0f : x))
ST_F1(Floor, vm::floor_exact(x))
ST_F1(Ceil, vm::ceil_exact(x))
ST_F1(Trunc, vm::trunc_exact(x))
ST_F1(Round, vm::round_exact(x))
ST_F1(RoundEven, std::nearbyint(x))
ST_F1(Fract, vm::fract_exact(x))
ST_F1(IsNan, uint32_t(x != x))
ST_F1(IsInf, uint32_t(std::fabs(x) == std::numeric_limits<float>::infinity()))

ST_F2(Lt, uint32_t(x < y))
ST_F2(Le, uint32_t(x <= y))
ST_F2(Gt, uint32_t(x > y))
ST_F2(Ge, uint32_t(x >= y))
ST_F2(Eq, uint32_t(x == y))
ST_F2(Ne, uint32_t(x != y))

// Integers: wrap-around arithmetic in uint32 (no signed-overflow UB).
template <class T>
constexpr T wrap(uint32_t v) {
  return static_cast<T>(v);
}
ST_F2(IAdd, wrap<T>(uint32_t(x) + uint32_t(y)))
ST_F2(ISub, wrap<T>(uint32_t(x) - uint32_t(y)))
ST_F2(IMul, wrap<T>(uint32_t(x) * uint32_t(y)))
ST_F1(INeg, wrap<T>(0u - uint32_t(x)))
ST_F1(IBitNot, wrap<T>(~uint32_t(x)))
ST_F2(IAnd, wrap<T>(uint32_t(x) & uint32_t(y)))
ST_F2(IOr, wrap<T>(uint32_t(x) | uint32_t(y)))
ST_F2(IXor, wrap<T>(uint32_t(x) ^ uint32_t(y)))
ST_F2(IShl, wrap<T>(uint32_t(x) << (uint32_t(y) & 31u)))
ST_F2(IShr, T(x >> (uint32_t(y) & 31u)))  // arithmetic on int32, logical on uint32
struct IDiv {
  template <class T>
  static T apply(T x, T y) {
    if (y == 0) return T(0);
    if constexpr (std::is_signed_v<T>) {
      if (x == std::numeric_limits<T>::min() && y == -1) return x;
    }
    return T(x / y);
  }
};
struct IMod {
  template <class T>
  static T apply(T x, T y) {
    if (y == 0) return T(0);
    if constexpr (std::is_signed_v<T>) {
      if (y == -1) return T(0);
    }
    return T(x % y);
  }
};
struct IAbs {
  template <class T>
  static T apply(T x) {
    if constexpr (std::is_signed_v<T>) return x < 0 ? wrap<T>(0u - uint32_t(x)) : x;
    return x;
  }
};
ST_F1(ISign, T(x > 0 ? T(1) : (x < 0 ? T(-1) : T(0))))

// Bools (uint32 lanes, any non-zero is true; results are 0/1).
ST_F2(BAnd, uint32_t((x != 0) & (y != 0)))
ST_F2(BOr, uint32_t((x != 0) | (y != 0)))
ST_F2(BXor, uint32_t((x != 0) != (y != 0)))
ST_F2(BEq, uint32_t((x != 0) == (y != 0)))
ST_F2(BNe, uint32_t((x != 0) != (y != 0)))
ST_F1(BNot, uint32_t(x == 0))

// Conversions, as scalar_ops.cpp's convert().
struct F2I {
  static int32_t apply(float v) { return (v > -2147483904.0f && v < 2147483648.0f) ? int32_t(v) : 0; }
};
struct F2U {
  static uint32_t apply(float v) { return (v > -1.0f && v < 4294967296.0f) ? uint32_t(v) : 0u; }
};
ST_F1(ToFloat, float(x))
ST_F1(BoolToFloat, x != 0 ? 1.0f : 0.0f)
ST_F1(BoolToInt, uint32_t(x != 0))
ST_F1(FloatToBool, uint32_t(x != 0.0f))
ST_F1(IntToBool, uint32_t(x != 0))

// Integer Div and Mod 8 lanes at a time through double division (x86 has no vector
// integer divide; the scalar loop ran one idiv per lane). For 32-bit operands the
// double quotient truncates to the exact integer quotient: a non-integer x / y is at
// least 1 / |y| from every integer, more than the rounding error |x / y| 2^-53 since
// |x| < 2^53. Then Mod is x - q y in wrapping arithmetic. IDiv/IMod's special cases
// fall out or are masked: y == 0 gives 0; INT_MIN / -1 overflows the conversion, whose
// "integer indefinite" 0x80000000 is INT_MIN, i.e. x, and its Mod wraps to 0.
template <bool kSigned, bool kMod>
void int_divmod(const KernelArgs& k) {
  const uint32_t* x = reinterpret_cast<const uint32_t*>(lanes(k, 0));
  const uint32_t* y = reinterpret_cast<const uint32_t*>(lanes(k, 1));
  uint32_t* d = static_cast<uint32_t*>(k.dst);
  const size_t n = k.n;
  size_t i = 0;
#if defined(__AVX512F__) && defined(__AVX512VL__)
  // maskz forms: no "undefined" operand (GCC 12 warns on the plain intrinsics)
  for (; i + 8 <= n; i += 8) {
    const __m256i xv = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(x + i));
    const __m256i yv = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(y + i));
    __m256i q;
    if constexpr (kSigned)
      q = _mm512_maskz_cvttpd_epi32(0xff, _mm512_div_pd(_mm512_maskz_cvtepi32_pd(0xff, xv), _mm512_maskz_cvtepi32_pd(0xff, yv)));
    else
      q = _mm512_maskz_cvttpd_epu32(0xff, _mm512_div_pd(_mm512_maskz_cvtepu32_pd(0xff, xv), _mm512_maskz_cvtepu32_pd(0xff, yv)));
    const __m256i r = kMod ? _mm256_sub_epi32(xv, _mm256_mullo_epi32(q, yv)) : q;
    const __mmask8 nonzero = _mm256_test_epi32_mask(yv, yv);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(d + i), _mm256_maskz_mov_epi32(nonzero, r));
  }
#endif
  using T = std::conditional_t<kSigned, int32_t, uint32_t>;
  for (; i < n; ++i) {
    const T a = static_cast<T>(x[i]), b = static_cast<T>(y[i]);
    d[i] = static_cast<uint32_t>(kMod ? IMod::apply(a, b) : IDiv::apply(a, b));
  }
}

template <class T>
Kernel integer_kernel(Op op) {
  switch (op) {
    case Op::Add: return &binary<T, T, IAdd>;
    case Op::Sub: return &binary<T, T, ISub>;
    case Op::Mul: return &binary<T, T, IMul>;
    case Op::Div: return &int_divmod<std::is_signed_v<T>, false>;
    case Op::Mod: return &int_divmod<std::is_signed_v<T>, true>;
    case Op::Min: return &binary<T, T, Min>;
    case Op::Max: return &binary<T, T, Max>;
    case Op::Neg: return &unary<T, T, INeg>;
    case Op::Abs: return &unary<T, T, IAbs>;
    case Op::Sign: return &unary<T, T, ISign>;
    case Op::BitAnd: return &binary<T, T, IAnd>;
    case Op::BitOr: return &binary<T, T, IOr>;
    case Op::BitXor: return &binary<T, T, IXor>;
    case Op::BitNot: return &unary<T, T, IBitNot>;
    case Op::Shl: return &binary<T, T, IShl>;
    case Op::Shr: return &binary<T, T, IShr>;
    default: return nullptr;
  }
}

template <class T>
Kernel compare_kernel(Op op) {
  switch (op) {
    case Op::Lt: return &binary<uint32_t, T, Lt>;
    case Op::Le: return &binary<uint32_t, T, Le>;
    case Op::Gt: return &binary<uint32_t, T, Gt>;
    case Op::Ge: return &binary<uint32_t, T, Ge>;
    case Op::Eq: return &binary<uint32_t, T, Eq>;
    case Op::Ne: return &binary<uint32_t, T, Ne>;
    default: return nullptr;
  }
}

Kernel float_kernel(Op op) {
  switch (op) {
    case Op::Add: return &binary<float, float, FAdd>;
    case Op::Sub: return &binary<float, float, FSub>;
    case Op::Mul: return &binary<float, float, FMul>;
    case Op::Div: return &binary<float, float, FDiv>;
    case Op::Mod: return &binary<float, float, FMod>;
    case Op::Min: return &binary<float, float, Min>;
    case Op::Max: return &binary<float, float, Max>;
    case Op::Neg: return &unary<float, float, FNeg>;
    case Op::Abs: return &unary<float, float, FAbs>;
    case Op::Sign: return &unary<float, float, FSign>;
    case Op::Floor: return &unary<float, float, Floor>;
    case Op::Ceil: return &unary<float, float, Ceil>;
    case Op::Trunc: return &unary<float, float, Trunc>;
    case Op::Round: return &unary<float, float, Round>;
    case Op::RoundEven: return &unary<float, float, RoundEven>;
    case Op::Fract: return &unary<float, float, Fract>;
    case Op::Sqrt: return &vm_unary<vm::sqrt>;
    case Op::InverseSqrt: return &vm_unary<vm::inversesqrt>;
    case Op::Exp: return &vm_unary<vm::exp>;
    case Op::Exp2: return &vm_unary<vm::exp2>;
    case Op::Log: return &vm_unary<vm::log>;
    case Op::Log2: return &vm_unary<vm::log2>;
    case Op::Pow: return &vm_binary<vm::pow>;
    case Op::Sin: return &vm_unary<vm::sin>;
    case Op::Cos: return &vm_unary<vm::cos>;
    case Op::Tan: return &vm_unary<vm::tan>;
    case Op::Asin: return &vm_unary<vm::asin>;
    case Op::Acos: return &vm_unary<vm::acos>;
    case Op::Atan: return &vm_unary<vm::atan>;
    case Op::Atan2: return &vm_binary<vm::atan2>;
    case Op::Sinh: return &vm_unary<vm::sinh>;
    case Op::Cosh: return &vm_unary<vm::cosh>;
    case Op::Tanh: return &vm_unary<vm::tanh>;
    case Op::Asinh: return &vm_unary<vm::asinh>;
    case Op::Acosh: return &vm_unary<vm::acosh>;
    case Op::Atanh: return &vm_unary<vm::atanh>;
    case Op::IsNan: return &unary<uint32_t, float, IsNan>;
    case Op::IsInf: return &unary<uint32_t, float, IsInf>;
    default: return compare_kernel<float>(op);
  }
}

Kernel convert_kernel(Type to, Type from) {
  if (to == from) return &copy_bits;
  switch (to) {
    case Type::F32:
      if (from == Type::I32) return &unary<float, int32_t, ToFloat>;
      if (from == Type::U32) return &unary<float, uint32_t, ToFloat>;
      return &unary<float, uint32_t, BoolToFloat>;
    case Type::I32:
      if (from == Type::F32) return &unary<int32_t, float, F2I>;
      if (from == Type::U32) return &copy_bits;
      return &unary<uint32_t, uint32_t, BoolToInt>;
    case Type::U32:
      if (from == Type::F32) return &unary<uint32_t, float, F2U>;
      if (from == Type::I32) return &copy_bits;
      return &unary<uint32_t, uint32_t, BoolToInt>;
    case Type::Bool:
      if (from == Type::F32) return &unary<uint32_t, float, FloatToBool>;
      return &unary<uint32_t, uint32_t, IntToBool>;
  }
  return nullptr;
}

// --- fused pairs ------------------------------------------------------------------------
// A: the first op's operand lanes (float, or uint32 bools); the intermediate and the other
// operand of the second op have the first op's result type T.

template <class A, class F1, class F2, bool kFirst, bool SA, bool SB, bool SC>
void fused_pair(const KernelArgs& k) {
  using T = decltype(F1::apply(A{}, A{}));
  using R = decltype(F2::apply(T{}, T{}));
  const A* __restrict a = static_cast<const A*>(k.arg[0]);
  const A* __restrict b = static_cast<const A*>(k.arg[1]);
  const T* __restrict c = static_cast<const T*>(k.arg[2]);
  R* __restrict d = static_cast<R*>(k.dst);
  const A av = a[0], bv = b[0];
  const T cv = c[0];
  const size_t n = k.n;
  for (size_t i = 0; i < n; ++i) {
    const T t = F1::apply(SA ? av : a[i], SB ? bv : b[i]);
    const T o = SC ? cv : c[i];
    d[i] = kFirst ? F2::apply(t, o) : F2::apply(o, t);
  }
}

// first unary: dst = second(first(arg0), arg1) or second(arg1, first(arg0)).
template <class A, class F1, class F2, bool kFirst, bool SC>
void fused_unary_pair(const KernelArgs& k) {
  using T = decltype(F1::apply(A{}));
  using R = decltype(F2::apply(T{}, T{}));
  const A* __restrict a = static_cast<const A*>(k.arg[0]);
  const T* __restrict c = static_cast<const T*>(k.arg[1]);
  R* __restrict d = static_cast<R*>(k.dst);
  const T cv = c[0];
  const size_t n = k.n;
  for (size_t i = 0; i < n; ++i) {
    const T t = F1::apply(a[i]);
    const T o = SC ? cv : c[i];
    d[i] = kFirst ? F2::apply(t, o) : F2::apply(o, t);
  }
}

template <class A, class F1, class F2, bool kFirst>
Kernel fused_by_scalars(const bool (&s)[3]) {
  if constexpr (requires(A x) { F1::apply(x); }) {  // unary first op: operands a, c
    if (s[0]) return nullptr;  // first(scalar) is a scalar step
    return s[1] ? &fused_unary_pair<A, F1, F2, kFirst, true> : &fused_unary_pair<A, F1, F2, kFirst, false>;
  } else {
    switch ((s[0] ? 4 : 0) | (s[1] ? 2 : 0) | (s[2] ? 1 : 0)) {
      case 0: return &fused_pair<A, F1, F2, kFirst, false, false, false>;
      case 1: return &fused_pair<A, F1, F2, kFirst, false, false, true>;
      case 2: return &fused_pair<A, F1, F2, kFirst, false, true, false>;
      case 3: return &fused_pair<A, F1, F2, kFirst, false, true, true>;
      case 4: return &fused_pair<A, F1, F2, kFirst, true, false, false>;
      case 5: return &fused_pair<A, F1, F2, kFirst, true, false, true>;
      default: return nullptr;  // first(scalar, scalar) is a scalar step, never an instruction
    }
  }
}

template <class A, class F1, class F2>
Kernel fused_by_position(bool first, const bool (&s)[3]) {
  return first ? fused_by_scalars<A, F1, F2, true>(s) : fused_by_scalars<A, F1, F2, false>(s);
}

template <class F1>
Kernel fused_float(Op second, bool first, const bool (&s)[3]) {
  switch (second) {
    case Op::Add: return fused_by_position<float, F1, FAdd>(first, s);
    case Op::Sub: return fused_by_position<float, F1, FSub>(first, s);
    case Op::Mul: return fused_by_position<float, F1, FMul>(first, s);
    case Op::Min: return fused_by_position<float, F1, Min>(first, s);
    case Op::Max: return fused_by_position<float, F1, Max>(first, s);
    default: return nullptr;
  }
}

template <class A, class F1>
Kernel fused_bool(Op second, bool first, const bool (&s)[3]) {
  switch (second) {
    case Op::And: return fused_by_position<A, F1, BAnd>(first, s);
    case Op::Or: return fused_by_position<A, F1, BOr>(first, s);
    default: return nullptr;
  }
}

// Integer pairs on the 32 bits: wrapping Add Sub Mul and the bit ops give the same bits
// for i32 and u32, so one set of kernels serves both; only Shr differs (arithmetic on
// i32). The plan fuses only pairs whose operands all have one integer type.
struct UShr {
  static uint32_t apply(uint32_t x, uint32_t y) { return x >> (y & 31u); }
};
struct SShr {
  static uint32_t apply(uint32_t x, uint32_t y) { return uint32_t(int32_t(x) >> (y & 31u)); }
};

template <class F1>
Kernel fused_int(Op second, bool is_signed, bool first, const bool (&s)[3]) {
  switch (second) {
    case Op::Add: return fused_by_position<uint32_t, F1, IAdd>(first, s);
    case Op::Sub: return fused_by_position<uint32_t, F1, ISub>(first, s);
    case Op::Mul: return fused_by_position<uint32_t, F1, IMul>(first, s);
    case Op::BitAnd: return fused_by_position<uint32_t, F1, IAnd>(first, s);
    case Op::BitOr: return fused_by_position<uint32_t, F1, IOr>(first, s);
    case Op::BitXor: return fused_by_position<uint32_t, F1, IXor>(first, s);
    case Op::Shl: return fused_by_position<uint32_t, F1, IShl>(first, s);
    case Op::Shr:
      return is_signed ? fused_by_position<uint32_t, F1, SShr>(first, s)
                       : fused_by_position<uint32_t, F1, UShr>(first, s);
    default: return nullptr;
  }
}

// t * t for t = first(a, b): the x*x of every length and dot product.
template <class F1, bool SA, bool SB>
void fused_square(const KernelArgs& k) {
  const float* __restrict a = static_cast<const float*>(k.arg[0]);
  const float* __restrict b = static_cast<const float*>(k.arg[1]);
  float* __restrict d = static_cast<float*>(k.dst);
  const float av = a[0], bv = b[0];
  const size_t n = k.n;
  for (size_t i = 0; i < n; ++i) {
    const float t = F1::apply(SA ? av : a[i], SB ? bv : b[i]);
    d[i] = t * t;
  }
}

template <class F1>
Kernel fused_square_by_scalars(const bool (&s)[3]) {
  if (s[0] && s[1]) return nullptr;
  if (s[0]) return &fused_square<F1, true, false>;
  return s[1] ? &fused_square<F1, false, true> : &fused_square<F1, false, false>;
}

// Select(c, first(a, b), d) in place: d = c ? first(a, b) : d, the loop-carried update
// x' = select(active, x + step, x) in one pass. a may be d itself (x + step reads x):
// each lane is read before it is written. Every lane computes first (no side effects),
// so the loop is a plain blend the compiler vectorises.
template <class T, class F1, bool SA, bool SB>
void select_op_into(const KernelArgs& k) {
  const uint32_t* __restrict c = static_cast<const uint32_t*>(k.arg[0]);
  const T* a = static_cast<const T*>(k.arg[1]);
  const T* b = static_cast<const T*>(k.arg[2]);
  T* d = static_cast<T*>(k.dst);
  const T av = a[0], bv = b[0];
  const size_t n = k.n;
  for (size_t i = 0; i < n; ++i) {
    const T t = F1::apply(SA ? av : a[i], SB ? bv : b[i]);
    d[i] = c[i] != 0 ? t : d[i];
  }
}

template <class T, class F1>
Kernel select_op_into_by_scalars(const bool (&s)[3]) {
  if (s[0] || (s[1] && s[2])) return nullptr;  // c is an instruction; first(scalar, scalar) a scalar step
  if (s[1]) return &select_op_into<T, F1, true, false>;
  return s[2] ? &select_op_into<T, F1, false, true> : &select_op_into<T, F1, false, false>;
}

}  // namespace

Kernel select_fused_into_kernel(Op first, Type type, const bool (&scalar)[3]) {
  if (type == Type::F32) {
    switch (first) {
      case Op::Add: return select_op_into_by_scalars<float, FAdd>(scalar);
      case Op::Sub: return select_op_into_by_scalars<float, FSub>(scalar);
      case Op::Mul: return select_op_into_by_scalars<float, FMul>(scalar);
      case Op::Min: return select_op_into_by_scalars<float, Min>(scalar);
      case Op::Max: return select_op_into_by_scalars<float, Max>(scalar);
      default: return nullptr;
    }
  }
  if (type == Type::I32 || type == Type::U32) {  // wrapping: the same bits for both
    switch (first) {
      case Op::Add: return select_op_into_by_scalars<uint32_t, IAdd>(scalar);
      case Op::Sub: return select_op_into_by_scalars<uint32_t, ISub>(scalar);
      default: return nullptr;
    }
  }
  return nullptr;
}

Kernel select_into_kernel() { return &select_into; }

Kernel select_fused_square(Op first, const bool (&scalar)[3]) {
  switch (first) {
    case Op::Add: return fused_square_by_scalars<FAdd>(scalar);
    case Op::Sub: return fused_square_by_scalars<FSub>(scalar);
    case Op::Mul: return fused_square_by_scalars<FMul>(scalar);
    case Op::Min: return fused_square_by_scalars<Min>(scalar);
    case Op::Max: return fused_square_by_scalars<Max>(scalar);
    default: return nullptr;
  }
}

Kernel select_fused_kernel(Op first, Type first_arg_type, Op second, bool intermediate_first,
                           const bool (&scalar)[3]) {
  const bool f32 = first_arg_type == Type::F32, boolean = first_arg_type == Type::Bool;
  const bool integer = first_arg_type == Type::I32 || first_arg_type == Type::U32;
  const bool is_signed = first_arg_type == Type::I32;
  if (integer) {
    switch (first) {
      case Op::Add: return fused_int<IAdd>(second, is_signed, intermediate_first, scalar);
      case Op::Sub: return fused_int<ISub>(second, is_signed, intermediate_first, scalar);
      case Op::Mul: return fused_int<IMul>(second, is_signed, intermediate_first, scalar);
      case Op::BitAnd: return fused_int<IAnd>(second, is_signed, intermediate_first, scalar);
      case Op::BitOr: return fused_int<IOr>(second, is_signed, intermediate_first, scalar);
      case Op::BitXor: return fused_int<IXor>(second, is_signed, intermediate_first, scalar);
      case Op::Shl: return fused_int<IShl>(second, is_signed, intermediate_first, scalar);
      case Op::Shr:
        return is_signed ? fused_int<SShr>(second, true, intermediate_first, scalar)
                         : fused_int<UShr>(second, false, intermediate_first, scalar);
      default: return nullptr;
    }
  }
  switch (first) {
    case Op::Add: return f32 ? fused_float<FAdd>(second, intermediate_first, scalar) : nullptr;
    case Op::Sub: return f32 ? fused_float<FSub>(second, intermediate_first, scalar) : nullptr;
    case Op::Mul: return f32 ? fused_float<FMul>(second, intermediate_first, scalar) : nullptr;
    case Op::Min: return f32 ? fused_float<Min>(second, intermediate_first, scalar) : nullptr;
    case Op::Max: return f32 ? fused_float<Max>(second, intermediate_first, scalar) : nullptr;
    case Op::Abs: return f32 ? fused_float<FAbs>(second, intermediate_first, scalar) : nullptr;
    case Op::Lt: return f32 ? fused_bool<float, Lt>(second, intermediate_first, scalar) : nullptr;
    case Op::Le: return f32 ? fused_bool<float, Le>(second, intermediate_first, scalar) : nullptr;
    case Op::Gt: return f32 ? fused_bool<float, Gt>(second, intermediate_first, scalar) : nullptr;
    case Op::Ge: return f32 ? fused_bool<float, Ge>(second, intermediate_first, scalar) : nullptr;
    case Op::Not: return boolean ? fused_bool<uint32_t, BNot>(second, intermediate_first, scalar) : nullptr;
    case Op::And: return boolean ? fused_bool<uint32_t, BAnd>(second, intermediate_first, scalar) : nullptr;
    case Op::Or: return boolean ? fused_bool<uint32_t, BOr>(second, intermediate_first, scalar) : nullptr;
    default: return nullptr;
  }
}

Kernel select_kernel(Op op, Type type, Type arg_type) {
  switch (op) {
    case Op::Const:
    case Op::Input: return nullptr;
    case Op::Select: return &select_bits;
    case Op::Bitcast: return arg_type == Type::F32 && type != Type::F32 ? &unary<uint32_t, float, FloatBits> : &copy_bits;
    case Op::Convert: return convert_kernel(type, arg_type);
    case Op::Texture: return &texture;
    case Op::And: return &binary<uint32_t, uint32_t, BAnd>;
    case Op::Or: return &binary<uint32_t, uint32_t, BOr>;
    case Op::Xor: return &binary<uint32_t, uint32_t, BXor>;
    case Op::Not: return &unary<uint32_t, uint32_t, BNot>;
    default: break;
  }
  switch (arg_type) {
    case Type::F32: return float_kernel(op);
    case Type::I32: {
      Kernel k = compare_kernel<int32_t>(op);
      return k ? k : integer_kernel<int32_t>(op);
    }
    case Type::U32: {
      Kernel k = compare_kernel<uint32_t>(op);
      return k ? k : integer_kernel<uint32_t>(op);
    }
    case Type::Bool:
      if (op == Op::Eq) return &binary<uint32_t, uint32_t, BEq>;
      if (op == Op::Ne) return &binary<uint32_t, uint32_t, BNe>;
      return nullptr;
  }
  return nullptr;
}

}  // namespace st::exec
