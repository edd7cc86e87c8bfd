// Collects diagnostics while compiling one source file: position, message and the source
// line for the caret; deduplicates repeats (an error inside a function inlined many times
// or a loop unrolled many times is reported once) and caps the error count.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "compiler/compile.h"
#include "compiler/ir.h"

namespace st {

// Thrown to stop compiling at once (too many errors, a resource limit); the diagnostic
// explaining why has already been recorded.
struct CompileAbort {};

class DiagnosticSink {
 public:
  DiagnosticSink(std::string file, std::string_view source, int max_errors);

  void error(SourceLoc loc, std::string message);     // throws CompileAbort past the cap
  void warning(SourceLoc loc, std::string message);
  [[noreturn]] void fatal(SourceLoc loc, std::string message);  // records, then aborts
  int error_count() const { return errors_; }
  // Errors raised, repeats of an already reported one included (those are not listed again).
  long errors_raised() const { return errors_raised_; }
  std::vector<Diagnostic> take() { return std::move(diags_); }
  const std::string& file() const { return file_; }

 private:
  void add(Diagnostic::Severity sev, SourceLoc loc, std::string message);
  std::string file_;
  std::vector<std::string> lines_;
  std::vector<Diagnostic> diags_;
  int max_errors_;
  int errors_ = 0;
  long errors_raised_ = 0;
};

// Edit distance, for "did you mean" suggestions.
int edit_distance(std::string_view a, std::string_view b);
// The closest candidate to `name` when it is close enough to be a plausible typo, else "".
std::string closest_name(std::string_view name, const std::vector<std::string>& candidates);

}  // namespace st
