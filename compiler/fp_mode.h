// Which floating-point semantics a compiled Program follows (docs/MESA_FP.md).
//
//   Strict  every GLSL operation is one IEEE single-precision step, in source order
//           (docs/ARCHITECTURE.md's default contract).
//   Mesa    the graph is rewritten as Mesa 22.3's GLSL IR and NIR rewrite it for llvmpipe
//           before running it: built-ins expanded in Mesa's order, constants reassociated,
//           products factored, comparisons with constants folded (compiler/fp_mesa.h), except
//           where `precise` asks for strict semantics. Interpreter, constant folding and the
//           executor still agree bit for bit: the rewritten graph is ordinary IR.
#pragma once

#include <optional>
#include <string_view>

namespace st {

enum class FpMode : unsigned char { Strict, Mesa };

inline std::string_view fp_mode_name(FpMode m) { return m == FpMode::Mesa ? "mesa" : "strict"; }

inline std::optional<FpMode> parse_fp_mode(std::string_view s) {
  if (s == "strict") return FpMode::Strict;
  if (s == "mesa") return FpMode::Mesa;
  return std::nullopt;
}

}  // namespace st
