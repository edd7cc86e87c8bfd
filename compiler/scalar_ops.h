// Scalar semantics of every SSA op: the single definition that constant folding, the
// reference interpreter and the runtime's tests agree on.
#pragma once

#include <bit>
#include <cstdint>

#include "compiler/ir.h"

namespace st {

// A 32-bit value of any node type; bool is stored as 0 or 1.
struct Value {
  uint32_t bits = 0;
  static Value f(float v) { return {std::bit_cast<uint32_t>(v)}; }
  static Value i(int32_t v) { return {static_cast<uint32_t>(v)}; }
  static Value u(uint32_t v) { return {v}; }
  static Value b(bool v) { return {v ? 1u : 0u}; }
  float as_f() const { return std::bit_cast<float>(bits); }
  int32_t as_i() const { return static_cast<int32_t>(bits); }
  uint32_t as_u() const { return bits; }
  bool as_b() const { return bits != 0; }
  bool operator==(const Value&) const = default;
};

// Evaluates `op` producing `type`, with operand values a, b, c of operand type
// `arg_type` (for Select, a is the bool condition and b, c share `type`; for Convert
// and Bitcast, arg_type is the source type). Texture is not handled here (the
// caller samples); Const/Input return `a`.
Value eval_op(Op op, Type type, Type arg_type, Value a, Value b = {}, Value c = {});

// The operand type eval_op needs for node n: the type of its first value operand.
Type operand_type(const Graph& g, const Node& n);

}  // namespace st
