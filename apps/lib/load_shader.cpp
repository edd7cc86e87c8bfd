#include "apps/lib/load_shader.h"

#include <stdexcept>

#include "apps/lib/cli.h"

namespace st {

LoadedShader load_shader(const std::string& path, const ShaderLoadOptions& options) {
  CompileResult compiled = compile_file(path, options.compile);
  if (!compiled.ok()) throw_compile_failure(compiled);
  LoadedShader s;
  s.warnings = compiled.format_diagnostics();
  s.program = std::move(*compiled.program);
  s.candidates = s.program.trace.size();
  if (options.trace) {
    try {
      s.passes = run_trace_passes(s.program, *options.trace, options.pass_log);
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
  }
  return s;
}

}  // namespace st
