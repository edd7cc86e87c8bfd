// The compiler's front door: GLSL-subset source in, scalar SSA Program (or diagnostics) out.
//
// Limits (each ends in one clear error, never a crash): CompileOptions::node_budget graph
// nodes; kMaxNestingDepth nested blocks/expressions/parentheses; kMaxLoopIterations unrolled
// iterations of one loop and kMaxTotalIterations over the whole program; kMaxInlineDepth
// nested function calls and kMaxInlinedCalls calls inlined in all; kMaxMacroExpansion tokens
// produced by the preprocessor; kMaxIdentifierLength characters in a name.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "compiler/fp_mode.h"
#include "compiler/ir.h"

namespace st {

inline constexpr int kMaxNestingDepth = 1000;  // parser levels: blocks, operators, parentheses
inline constexpr int kMaxLoopIterations = 65536;
inline constexpr long kMaxTotalIterations = 1L << 18;
inline constexpr int kMaxInlineDepth = 64;
inline constexpr long kMaxInlinedCalls = 1L << 18;  // as kMaxTotalIterations: a call per iteration
inline constexpr size_t kMaxMacroExpansion = 1'000'000;
inline constexpr size_t kMaxIdentifierLength = 1024;
inline constexpr uintmax_t kMaxSourceBytes = uintmax_t(4) << 20;  // compile_file

struct Diagnostic {
  enum class Severity { Error, Warning, Note } severity = Severity::Error;
  std::string file;
  int line = 0, col = 0;
  std::string message;
  std::string source_line;
};

struct CompileOptions {
  size_t node_budget = 4'000'000;  // graph nodes before "program too large" error
  int max_errors = 20;
  std::vector<std::pair<std::string, std::string>> defines;  // -D NAME=VALUE
  // Floating-point semantics (compiler/fp_mode.h). Part of what a Program computes, so every
  // tool that compiles a shader (render, train, infer) carries it with its other options.
  FpMode fp_mode = FpMode::Strict;
  // Keep every loop-carried value of every iteration, read or not (dead-node elimination
  // drops those no output reads): shadec simplify cuts a loop short by reading the values
  // after an earlier iteration. The Program then holds nodes no output needs.
  bool keep_loop_values = false;
};

struct CompileResult {
  std::optional<Program> program;  // set iff no errors
  std::vector<Diagnostic> diagnostics;
  bool unreadable = false;  // compile_file could not read the file: nothing was compiled
  bool ok() const;
  // "file:line:col: error: msg\n  <source line>\n  ^\n" for each diagnostic.
  std::string format_diagnostics() const;
};

CompileResult compile_source(std::string_view source, std::string_view file_name,
                             const CompileOptions& options = {});
// A missing or unreadable file gives one diagnostic naming it.
CompileResult compile_file(const std::string& path, const CompileOptions& options = {});

}  // namespace st
