// The one way from a shader file to a program ready to run: compile it (with its defines),
// then, when asked, select its trace with the trace passes (compiler/passes/pipeline.h).
// Every app and bench loads its shaders here, so a compile error, a warning or a bad trace
// strategy is met the same way everywhere.
#pragma once

#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "compiler/compile.h"
#include "compiler/ir.h"
#include "compiler/passes/pipeline.h"

namespace st {

struct ShaderLoadOptions {
  CompileOptions compile;
  // Nothing: no trace passes, Program::trace keeps every candidate the front end lowered.
  std::optional<TracePipelineOptions> trace;
  std::ostream* pass_log = nullptr;  // where --dump-after and --time-passes write
};

struct LoadedShader {
  Program program;
  std::string warnings;            // the formatted diagnostics of a shader that compiled
  size_t candidates = 0;           // the trace length as lowered, before the trace passes
  std::vector<PassReport> passes;  // one per trace pass that ran (empty without trace options)
};

// Throws ShaderError (apps/lib/cli.h) with the diagnostics of a shader that does not compile,
// std::runtime_error for a file that cannot be read or an importance file that is not
// valid, and UsageError for trace options the passes refuse (an unknown strategy or pass).
LoadedShader load_shader(const std::string& path, const ShaderLoadOptions& options = {});

// The same with the trace passes run as `trace` says.
inline LoadedShader load_shader(const std::string& path, const TracePipelineOptions& trace) {
  ShaderLoadOptions o;
  o.trace = trace;
  return load_shader(path, o);
}

}  // namespace st
