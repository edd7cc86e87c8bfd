#include "compiler/scalar_ops.h"

#include <cmath>
#include <limits>

namespace st {
namespace {

// f32 -> int conversion: truncate toward zero; NaN and out-of-range give 0 so that the
// result is defined (GLSL leaves it undefined) and identical in every backend.
int32_t f32_to_i32(float v) {
  if (!(v > -2147483904.0f && v < 2147483648.0f)) return 0;
  return static_cast<int32_t>(v);
}
uint32_t f32_to_u32(float v) {
  if (!(v > -1.0f && v < 4294967296.0f)) return 0;
  return static_cast<uint32_t>(v);
}

float fsign(float x) { return x > 0.0f ? 1.0f : (x < 0.0f ? -1.0f : x); }

template <class T>
T int_sign(T x) {
  return x > 0 ? T(1) : (x < 0 ? T(-1) : T(0));
}

Value eval_float(Op op, float x, float y) {
  switch (op) {
    case Op::Add: return Value::f(x + y);
    case Op::Sub: return Value::f(x - y);
    case Op::Mul: return Value::f(x * y);
    case Op::Div: return Value::f(x / y);
    case Op::Neg: return Value::f(-x);
    case Op::Mod: {
      float q = x / y;
      float fl = std::floor(q);
      float prod = y * fl;
      return Value::f(x - prod);
    }
    case Op::Min: return Value::f(y < x ? y : x);
    case Op::Max: return Value::f(x < y ? y : x);
    case Op::Abs: return Value::f(std::fabs(x));
    case Op::Sign: return Value::f(fsign(x));
    case Op::Floor: return Value::f(std::floor(x));
    case Op::Ceil: return Value::f(std::ceil(x));
    case Op::Trunc: return Value::f(std::trunc(x));
    case Op::Round: return Value::f(std::round(x));
    case Op::RoundEven: return Value::f(std::nearbyint(x));
    case Op::Fract: return Value::f(x - std::floor(x));
    case Op::Sqrt: return Value::f(std::sqrt(x));
    case Op::InverseSqrt: return Value::f(1.0f / std::sqrt(x));
    case Op::Exp: return Value::f(std::exp(x));
    case Op::Exp2: return Value::f(std::exp2(x));
    case Op::Log: return Value::f(std::log(x));
    case Op::Log2: return Value::f(std::log2(x));
    case Op::Pow: return Value::f(std::pow(x, y));
    case Op::Sin: return Value::f(std::sin(x));
    case Op::Cos: return Value::f(std::cos(x));
    case Op::Tan: return Value::f(std::tan(x));
    case Op::Asin: return Value::f(std::asin(x));
    case Op::Acos: return Value::f(std::acos(x));
    case Op::Atan: return Value::f(std::atan(x));
    case Op::Atan2: return Value::f(std::atan2(x, y));
    case Op::Sinh: return Value::f(std::sinh(x));
    case Op::Cosh: return Value::f(std::cosh(x));
    case Op::Tanh: return Value::f(std::tanh(x));
    case Op::Asinh: return Value::f(std::asinh(x));
    case Op::Acosh: return Value::f(std::acosh(x));
    case Op::Atanh: return Value::f(std::atanh(x));
    case Op::Lt: return Value::b(x < y);
    case Op::Le: return Value::b(x <= y);
    case Op::Gt: return Value::b(x > y);
    case Op::Ge: return Value::b(x >= y);
    case Op::Eq: return Value::b(x == y);
    case Op::Ne: return Value::b(x != y);
    case Op::IsNan: return Value::b(std::isnan(x));
    case Op::IsInf: return Value::b(std::isinf(x));
    default: return {};
  }
}

template <class T>
Value make_int(T v) {
  return Value::u(static_cast<uint32_t>(v));
}

template <class T>
Value eval_int(Op op, T x, T y) {
  using U = uint32_t;
  switch (op) {
    // Wrap-around arithmetic done in unsigned to avoid C++ signed-overflow UB.
    case Op::Add: return make_int(static_cast<T>(U(x) + U(y)));
    case Op::Sub: return make_int(static_cast<T>(U(x) - U(y)));
    case Op::Mul: return make_int(static_cast<T>(U(x) * U(y)));
    case Op::Neg: return make_int(static_cast<T>(U(0) - U(x)));
    case Op::Div:
      if (y == 0) return make_int(T(0));
      if constexpr (std::is_signed_v<T>) {
        if (x == std::numeric_limits<T>::min() && y == -1) return make_int(x);
      }
      return make_int(static_cast<T>(x / y));
    case Op::Mod:
      if (y == 0) return make_int(T(0));
      if constexpr (std::is_signed_v<T>) {
        if (y == -1) return make_int(T(0));
      }
      return make_int(static_cast<T>(x % y));
    case Op::Min: return make_int(y < x ? y : x);
    case Op::Max: return make_int(x < y ? y : x);
    case Op::Abs:
      if constexpr (std::is_signed_v<T>) return make_int(x < 0 ? static_cast<T>(U(0) - U(x)) : x);
      return make_int(x);
    case Op::Sign: return make_int(int_sign(x));
    case Op::BitAnd: return make_int(static_cast<T>(U(x) & U(y)));
    case Op::BitOr: return make_int(static_cast<T>(U(x) | U(y)));
    case Op::BitXor: return make_int(static_cast<T>(U(x) ^ U(y)));
    case Op::BitNot: return make_int(static_cast<T>(~U(x)));
    case Op::Shl: return make_int(static_cast<T>(U(x) << (U(y) & 31u)));
    case Op::Shr: return make_int(static_cast<T>(x >> (U(y) & 31u)));
    case Op::Lt: return Value::b(x < y);
    case Op::Le: return Value::b(x <= y);
    case Op::Gt: return Value::b(x > y);
    case Op::Ge: return Value::b(x >= y);
    case Op::Eq: return Value::b(x == y);
    case Op::Ne: return Value::b(x != y);
    default: return {};
  }
}

Value convert(Type to, Type from, Value v) {
  switch (to) {
    case Type::F32:
      switch (from) {
        case Type::F32: return v;
        case Type::I32: return Value::f(static_cast<float>(v.as_i()));
        case Type::U32: return Value::f(static_cast<float>(v.as_u()));
        case Type::Bool: return Value::f(v.as_b() ? 1.0f : 0.0f);
      }
      break;
    case Type::I32:
      switch (from) {
        case Type::F32: return Value::i(f32_to_i32(v.as_f()));
        case Type::I32:
        case Type::U32: return v;
        case Type::Bool: return Value::i(v.as_b() ? 1 : 0);
      }
      break;
    case Type::U32:
      switch (from) {
        case Type::F32: return Value::u(f32_to_u32(v.as_f()));
        case Type::I32:
        case Type::U32: return v;
        case Type::Bool: return Value::u(v.as_b() ? 1u : 0u);
      }
      break;
    case Type::Bool:
      switch (from) {
        case Type::F32: return Value::b(v.as_f() != 0.0f);
        case Type::I32:
        case Type::U32: return Value::b(v.bits != 0);
        case Type::Bool: return v;
      }
      break;
  }
  return {};
}

}  // namespace

Value eval_op(Op op, Type type, Type arg_type, Value a, Value b, Value c) {
  switch (op) {
    case Op::Const:
    case Op::Input:
    case Op::Texture: return a;
    case Op::Select: return a.as_b() ? b : c;
    case Op::Convert: return convert(type, arg_type, a);
    case Op::Bitcast: return a;
    case Op::And: return Value::b(a.as_b() && b.as_b());
    case Op::Or: return Value::b(a.as_b() || b.as_b());
    case Op::Xor: return Value::b(a.as_b() != b.as_b());
    case Op::Not: return Value::b(!a.as_b());
    default: break;
  }
  switch (arg_type) {
    case Type::F32: return eval_float(op, a.as_f(), b.as_f());
    case Type::I32: return eval_int<int32_t>(op, a.as_i(), b.as_i());
    case Type::U32: return eval_int<uint32_t>(op, a.as_u(), b.as_u());
    case Type::Bool:
      // Eq/Ne on bools.
      if (op == Op::Eq) return Value::b(a.as_b() == b.as_b());
      if (op == Op::Ne) return Value::b(a.as_b() != b.as_b());
      return {};
  }
  return {};
}

Type operand_type(const Graph& g, const Node& n) {
  if (n.num_args == 0) return n.type;
  if (n.op == Op::Select) return g[n.arg(1)].type;
  return g[n.arg(0)].type;
}

}  // namespace st
