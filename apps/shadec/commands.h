// The subcommands of `shadec`; each lives in its own apps/shadec/<name>.cpp.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "compiler/compile.h"

namespace st {

// argv[0] is the subcommand name; each returns the process exit status (apps/lib/cli.h).
int shadec_check(int argc, char** argv);
int shadec_info(int argc, char** argv);
int shadec_render(int argc, char** argv);
int shadec_simplify(int argc, char** argv);
int shadec_simulate(int argc, char** argv);

// -D NAME[=VALUE] arguments as compile options (VALUE defaults to 1).
inline CompileOptions compile_options_from_defines(const std::vector<std::string>& defines) {
  CompileOptions options;
  for (const std::string& d : defines) {
    const size_t eq = d.find('=');
    options.defines.emplace_back(d.substr(0, eq), eq == std::string::npos ? "1" : d.substr(eq + 1));
  }
  return options;
}

// --fp strict|mesa (compiler/fp_mode.h); a value outside the two is a usage error (exit 2).
inline void add_fp_option(CLI::App& app, std::string& value) {
  app.add_option("--fp", value, "floating point: strict (IEEE step by step) or mesa (as Mesa's llvmpipe computes it)")
      ->check(CLI::IsMember({"strict", "mesa"}))
      ->capture_default_str();
}
inline FpMode fp_mode_of(const std::string& value) { return parse_fp_mode(value).value_or(FpMode::Strict); }

}  // namespace st
