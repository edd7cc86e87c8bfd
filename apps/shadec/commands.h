// The subcommands of `shadec`; each lives in its own apps/lib/shadec_<name>.cpp.
#pragma once

#include <string>
#include <vector>

#include "compiler/compile.h"

namespace st {

// argv[0] is the subcommand name; each returns the process exit status (apps/lib/cli.h).
int shadec_check(int argc, char** argv);
int shadec_info(int argc, char** argv);
int shadec_render(int argc, char** argv);

// -D NAME[=VALUE] arguments as compile options (VALUE defaults to 1).
inline CompileOptions compile_options_from_defines(const std::vector<std::string>& defines) {
  CompileOptions options;
  for (const std::string& d : defines) {
    const size_t eq = d.find('=');
    options.defines.emplace_back(d.substr(0, eq), eq == std::string::npos ? "1" : d.substr(eq + 1));
  }
  return options;
}

}  // namespace st
