// Writing a Program back out as a Shadertoy-style GLSL shader: the inverse of the front end,
// for tools that edit the graph (shader simplification) and must hand the result to our own
// compiler and to a real GLSL implementation (Mesa) again.
//
// The shader is `void mainImage(out vec4 fragColor, in vec2 fragCoord)` plus the global `in`
// declarations of the per-pixel inputs the program reads (with the types the renderer gives
// them, compiler/shader_inputs.h, even where dead-node elimination left only some
// components) and one global `out` per Program::outputs[1..]. Uniforms are named as the
// compiler predeclares them. Inside mainImage every node that reaches an output becomes one
// declaration `T v<id> = ...;`, in program order, so the text has no nesting and its size is
// linear in the graph; constants and inputs are written where they are used.
//
// Each op is written in the GLSL spelling that compiler/lower_*.cpp lowers to that op alone,
// so compiling the text (in FpMode::Strict: the graph already holds whatever rewrites its own
// fp mode made) gives a program whose outputs equal the original's bit for bit at every
// pixel; the graph may differ (hash-consing merges equal nodes and constant operands fold).
// Float constants are written with as few digits as read back exactly (strtof, as the parser
// reads them), non-finite ones as uintBitsToFloat of their bits. Where GLSL has no operator
// for an op on a type, an equivalent is written (abs of a uint is the value itself). A filtered
// lookup at level 0 is written texture(), at any other level textureLod() (both lower to the
// same node); a texelFetch takes the ints its coordinates were converted from, or the floats
// converted back, exact for the whole numbers in int range that the op is defined on.
//
// The quad parity the derivatives read (InputKind::QuadParity) is written from fragCoord as
// compiler/LANGUAGE.md defines it, the pixel index's lowest bit, `float(int(floor(fragCoord.x))
// & 1)`. That is the renderer's value wherever the sample lies in its own pixel, which is every
// pixel centre (Mesa, a GPU, an unjittered render); a jittered sample that falls into the
// neighbouring pixel takes its derivatives with the other neighbour.
//
// Throws std::runtime_error naming the node or slot for a program that fails validate() or
// holds something GLSL cannot say: an ordering comparison of bools, a bitcast to or from bool,
// a texelFetch at a constant that is not a whole number, an input the compiler does not
// predeclare, an output name that collides with the emitter's own names.
#pragma once

#include <string>
#include <vector>

#include "compiler/ir.h"

namespace st {

struct GlslEmitOptions {
  std::vector<std::string> header_comment;  // lines written as `// ...` at the top
  // A node's source variable (Graph::name_of, e.g. "col.x") as a trailing comment on its
  // declaration. Off keeps the text smallest: the compiler reads at most kMaxSourceBytes
  // from a file and kMaxMacroExpansion tokens.
  bool variable_comments = true;
};

// Every node reachable from the outputs becomes one statement, in program order.
std::string emit_glsl(const Program& program, const GlslEmitOptions& options = {});

}  // namespace st
