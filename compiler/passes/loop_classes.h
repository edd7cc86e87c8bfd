// Pass "loop_classes": classifies every unrolled loop (paper Appendix A) and keeps only the
// final iteration of iterative-improvement loops in the trace (§3.2: each iteration of a
// ray march refines the previous one, so the last is the most informative).
//
// For a loop-carried variable X with values X_0 (before the loop) .. X_n:
//   additive   X_n = X_{n-1} + Z for every iteration (Z arbitrary), also in the equivalent
//              forms Z + X_{n-1}, X_{n-1} - Z, and under masks select(c, update, X_{n-1})
//              or select(c, X_{n-1}, update) from break/continue/if, or branches that
//              each add something (select(c, X+Z1, X+Z2)), or several such updates in
//              one iteration ((X + Z1) + Z2); an iteration that leaves X unchanged is allowed.
//   dependent  Y_n = select(cond, Y_{n-1}, f(X_n, X_{n-1}, C)) (either select order, any
//              nesting of masks, no select at all, the boolean forms Y_{n-1} && f and
//              Y_{n-1} || f, or min/max(Y_{n-1}, f)), where f reads only additive variables at n or n-1 and values
//              C computed outside the loop. A dependent variable updated without a mask is
//              a function of the additive ones (the "parametric form" of §3.2), so f may
//              read it too (found by iterating to a fixed point).
// A loop is iterative when it has at least one output variable (CarriedValue::
// used_after_loop, not a compile-time constant) and all of them are additive or dependent;
// otherwise it is plain. LoopInfo::override_class (the loop_class pragma) wins.
// The result is stored in LoopInfo::trace_class, which the trace manifest reports.
#pragma once

#include <vector>

#include "compiler/passes/trace_util.h"

namespace st {

enum class LoopVariableKind { Constant, Additive, Dependent, Other };
std::string_view loop_variable_kind_name(LoopVariableKind k);

struct LoopClassification {
  LoopClassOverride loop_class = LoopClassOverride::Plain;  // Iterative or Plain, after the pragma
  LoopClassOverride detected = LoopClassOverride::Plain;    // what the rules alone say
  bool overridden = false;                                  // the pragma changed the class
  std::vector<LoopVariableKind> variables;  // per LoopInfo::carried entry
};

// Classifies one loop without changing the program.
LoopClassification classify_loop(const Program& program, int loop);

// Classifies all loops (sets LoopInfo::trace_class) and drops non-final iterations of
// iterative loops from the trace.
PassOutcome classify_loops(Program& program);

}  // namespace st
