#include "compiler/compile.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "compiler/dce.h"
#include "compiler/diagnostics.h"
#include "compiler/fp_mesa.h"
#include "compiler/lexer.h"
#include "compiler/lowering.h"
#include "compiler/parser.h"
#include "compiler/preprocessor.h"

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
    if (d.line > 0) out += std::string(":") + std::to_string(d.line) + std::string(":") + std::to_string(d.col);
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

namespace {

// GLSL accepts CR, LF and CR LF as line ends (GLSL ES 3.00 section 3.1); the front end
// counts lines by LF only. A UTF-8 byte-order mark, which editors on Windows put first and
// GL drivers skip, goes too (columns then count from the character after it).
std::string normalized_source(std::string_view source) {
  if (source.substr(0, 3) == "\xef\xbb\xbf") source.remove_prefix(3);
  std::string out;
  out.reserve(source.size());
  for (size_t i = 0; i < source.size(); ++i) {
    if (source[i] != '\r') out += source[i];
    else if (i + 1 >= source.size() || source[i + 1] != '\n') out += '\n';
  }
  return out;
}

}  // namespace

CompileResult compile_source(std::string_view raw_source, std::string_view file_name,
                             const CompileOptions& options) {
  const std::string normalized = normalized_source(raw_source);
  const std::string_view source = normalized;
  CompileResult result;
  DiagnosticSink sink(std::string(file_name), source, options.max_errors);
  Program program;
  program.graph.files.emplace_back(file_name);
  try {
    std::vector<Token> tokens = lex(source, 0, sink);
    tokens = preprocess(tokens, options.defines, sink);
    TranslationUnit tu = parse(tokens, sink);
    // Lowering a tree with syntax errors would mostly report their consequences.
    if (sink.error_count() == 0) {
      Lowerer lowerer(tu, sink, options, program);
      lowerer.lower_shader();
      // Functions never called are still checked, so their errors are reported.
      std::vector<bool> used = lowerer.functions_used();
      for (size_t f = 0; f < tu.functions.size(); ++f) {
        if (used[f] || !tu.functions[f].body || tu.functions[f].name == "mainImage") continue;
        Program scratch;
        scratch.graph.files.emplace_back(file_name);
        Lowerer checker(tu, sink, options, scratch);
        checker.check_function(tu.functions[f]);
        const std::vector<bool>& inner = checker.functions_used();
        for (size_t k = 0; k < inner.size(); ++k)
          if (inner[k]) used[k] = true;
      }
    }
    if (sink.error_count() == 0) {
      if (options.fp_mode == FpMode::Mesa) apply_mesa_fp_rules(program);
      if (options.keep_loop_values) {
        // As an extra output for the one elimination, then gone: no tool sees it.
        Output values{"loop values", {}, {}};
        for (const LoopInfo& l : program.loops)
          for (const CarriedValue& cv : l.carried) {
            if (cv.before != kNoNode) values.components.push_back(cv.before);
            values.components.insert(values.components.end(), cv.after.begin(), cv.after.end());
          }
        program.outputs.push_back(std::move(values));
        eliminate_dead_nodes(program);
        program.outputs.pop_back();
      } else {
        eliminate_dead_nodes(program);
      }
      result.program = std::move(program);
    }
  } catch (const CompileAbort&) {
  }
  result.diagnostics = sink.take();
  return result;
}

CompileResult compile_file(const std::string& path, const CompileOptions& options) {
  auto failure = [&](const std::string& message) {
    CompileResult r;
    r.unreadable = true;
    Diagnostic d;
    d.file = path;
    d.message = message;
    r.diagnostics.push_back(std::move(d));
    return r;
  };
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) return failure("cannot open shader file '" + path + "': no such file");
  if (!std::filesystem::is_regular_file(status))
    return failure("shader '" + path + "' is not a regular file (a directory or a device?)");
  if (std::filesystem::file_size(path, ec) > kMaxSourceBytes)
    return failure("shader '" + path + "' is larger than " + std::to_string(kMaxSourceBytes >> 20) + " MiB");
  std::ifstream in(path, std::ios::binary);
  if (!in) return failure("cannot open shader file '" + path + "'");
  std::ostringstream ss;
  ss << in.rdbuf();
  return compile_source(ss.str(), path, options);
}

}  // namespace st
