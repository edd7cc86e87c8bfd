// Pass "affine": drops a node that differs from a traced neighbour (its operand) only by
// adding, subtracting or multiplying a literal constant, dividing by one, or negating
// (paper §3.2, docs/REPRODUCTION.md §3). Such a channel is an affine image of the neighbour,
// which whitening would map to (almost) the same feature. Chains collapse to their root:
// in x -> 2x -> 2x+3 only x stays. Where the operand is not traced (hidden in a black
// box, or dropped as constant), the affine node is the only witness and stays.
#pragma once

#include "compiler/passes/trace_util.h"

namespace st {

PassOutcome drop_affine_neighbours(Program& program);

}  // namespace st
