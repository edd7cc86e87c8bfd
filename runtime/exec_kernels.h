// Lane kernels of the executor: one function per (op, result type, operand type), each a
// tight loop over the lanes of a chunk. Semantics are those of eval_op
// (compiler/scalar_ops.h), bit for bit, except the transcendental functions, which are
// runtime/vmath.h's (documented ulp bounds).
#pragma once

#include <cstddef>
#include <cstdint>

#include "compiler/ir.h"
#include "runtime/texture_sampler.h"

namespace st::exec {

// Operands of one kernel call. Each operand is either `n` lanes or, when scalar[i] is
// set, one value broadcast to every lane. Every value is 32 bits: float, int32, uint32
// or bool as 0/1 (kernels reading bools treat any non-zero as true).
struct KernelArgs {
  const void* arg[3] = {nullptr, nullptr, nullptr};
  bool scalar[3] = {false, false, false};
  void* dst = nullptr;       // n lanes; never aliases an operand (but see the in-place selects)
  size_t n = 0;
  uint32_t imm = 0;
  const TextureSampler* textures = nullptr;
  float* scratch = nullptr;  // room for 3 * n floats, for broadcasting scalar operands
};

using Kernel = void (*)(const KernelArgs&);

// The kernel computing `op` with result `type` from operands of `arg_type` (as
// operand_type() gives it); null for Const and Input, which are not instructions.
Kernel select_kernel(Op op, Type type, Type arg_type);

// Select(c, a, b) computed in place: dst is b's buffer (arg[2] == dst, the one exception
// to "never aliases"), lanes where c holds get a; c is never broadcast.
Kernel select_into_kernel();

// Select(c, first(a, b), x) in place, for a first op whose only reader is the select:
// arg[0] = c, arg[1] = a, arg[2] = b, dst = x's buffer (a or b may be that buffer too);
// lanes where c holds get first(a, b), the others keep x. first in Add Sub Mul Min Max on
// f32, or Add Sub on i32/u32 (type); c is never broadcast. Null otherwise.
Kernel select_fused_into_kernel(Op first, Type type, const bool (&scalar)[3]);

// Two ops in one pass over the lanes, for a value whose only reader is the second:
// dst = second(first(arg0, arg1), arg2) (intermediate_first) or
// second(arg2, first(arg0, arg1)); for a unary first op (Abs, Not) the operands are arg0
// and arg1: second(first(arg0), arg1). Each op computes as on its own (floats round
// per op, no contraction), so the result is bit-identical to the two kernels. `scalar`
// says which operands are broadcast (fixed at plan time); first_arg_type is the first
// op's operand type. Null where the pair has no fused kernel. Pairs: first in Add Sub
// Mul Min Max Abs on f32, second in Add Sub Mul Min Max; or first in Lt Le Gt Ge on f32
// or Not And Or on bool, second And or Or; or both in Add Sub Mul BitAnd BitOr BitXor Shl
// Shr on one integer type (first_arg_type; every operand of both ops of that type).
Kernel select_fused_kernel(Op first, Type first_arg_type, Op second, bool intermediate_first,
                           const bool (&scalar)[3]);
// dst = t * t with t = first(arg0, arg1), first in Add Sub Mul Min Max on f32 (the
// squares of lengths and dot products); null otherwise.
Kernel select_fused_square(Op first, const bool (&scalar)[3]);

}  // namespace st::exec
