// The floating-point rewrites of FpMode::Mesa: the inexact algebraic rules of Mesa 22.3's
// nir_opt_algebraic that change float results for llvmpipe, applied to a lowered Program
// (docs/MESA_FP.md §3 names each rule and the experiment that confirmed it):
//
//   cancellation       (a + b) - a        -> b                (and a + (b - a) -> b)
//   distribution       a*b + a*c          -> a*(b + c)
//   constant chains    #a + (b + #c)      -> (a + c) + b      (and with subtractions)
//                      #a * (b * #c)      -> (a * c) * b
//   constants upwards  (a + b) + #c       -> (a + c) + b      (a, b not constant, a + b used once)
//                      (a * b) * #c       -> (a * c) * b      (likewise, and the product used once)
//
// "Used once" counts as NIR does in a loop body, where the rules first run, before Mesa
// unrolls the loop: a value carried to the next iteration has one use there (the phi).
//   comparisons        (a + #b) < #c      -> a < (c - b)      (the sum used once; every comparison)
//                      (a + b) < 0        -> a < -b           (likewise)
//   powers             pow(a, 1|2|4)      -> a, a*a, (a*a)*(a*a);  pow(2, a) -> exp2(a)
//
// Values stored into `precise` variables (Program::precise_values), and every node they are
// computed from, keep their strict form, as NIR's exact flag keeps those instructions out of
// the inexact rules. Mesa's built-in expansions (dot products, mix, smoothstep, exp, log) are
// the lowering's (CompileOptions::fp_mode), not rewrites.
//
// Runs on the lowered graph before dead-node elimination, which then drops what the rewrites
// left unused. Rebuilds the graph in program order through a GraphBuilder, so the result is
// hash-consed and constant-folded like any lowered graph, and remaps every node id the Program
// holds.
#pragma once

#include "compiler/ir.h"

namespace st {

// Returns the number of nodes a rule rewrote.
size_t apply_mesa_fp_rules(Program& program);

}  // namespace st
