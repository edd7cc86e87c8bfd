#include "compiler/compile.h"

#include <fstream>
#include <sstream>

#include "compiler/diagnostics.h"

namespace st {

bool CompileResult::ok() const {
  for (const Diagnostic& d : diagnostics)
    if (d.severity == Diagnostic::Severity::Error) return false;
  return program.has_value();
}

std::string CompileResult::format_diagnostics() const {
  std::string out;
  for (const Diagnostic& d : diagnostics) {
    const char* sev = d.severity == Diagnostic::Severity::Error     ? "error"
                      : d.severity == Diagnostic::Severity::Warning ? "warning"
                                                                    : "note";
    out += d.file;
    if (d.line > 0) out += ":" + std::to_string(d.line) + ":" + std::to_string(d.col);
    out += ": ";
    out += sev;
    out += ": " + d.message + "\n";
    if (d.line > 0 && !d.source_line.empty()) {
      out += "  " + d.source_line + "\n  ";
      // Keep tabs so the caret lines up under the source line in a terminal.
      for (int i = 1; i < d.col && size_t(i - 1) < d.source_line.size(); ++i)
        out += d.source_line[size_t(i - 1)] == '\t' ? '\t' : ' ';
      out += "^\n";
    }
  }
  return out;
}

CompileResult compile_source(std::string_view source, std::string_view file_name,
                             const CompileOptions& options) {
  CompileResult result;
  DiagnosticSink sink(std::string(file_name), source, options.max_errors);
  try {
    sink.error({0, 1, 1}, "the compiler front end is still being built");
  } catch (const CompileAbort&) {
  }
  result.diagnostics = sink.take();
  return result;
}

CompileResult compile_file(const std::string& path, const CompileOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    CompileResult r;
    Diagnostic d;
    d.file = path;
    d.message = "cannot open shader file '" + path + "'";
    r.diagnostics.push_back(std::move(d));
    return r;
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  return compile_source(ss.str(), path, options);
}

}  // namespace st
