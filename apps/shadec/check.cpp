// shadec check FILE...: compile each shader and print its diagnostics. Exit 0 when all
// compile cleanly, 3 when one has errors, 1 when one could not be read, 2 on bad usage.
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "apps/lib/cli.h"
#include "apps/shadec/commands.h"
#include "compiler/compile.h"

namespace st {

int shadec_check(int argc, char** argv) {
  CLI::App app{"Compile shaders and report diagnostics (exit 0 when clean)", "shadec check"};
  std::vector<std::string> files;
  std::vector<std::string> defines;
  bool quiet = false;
  std::string fp(fp_mode_name(CompileOptions{}.fp_mode));
  app.add_option("files", files, "shader files (.glsl)")->required();
  add_fp_option(app, fp);
  app.add_option("-D,--define", defines, "preprocessor definition NAME or NAME=VALUE");
  app.add_flag("-q,--quiet", quiet, "print nothing for shaders that compile cleanly");
  if (const auto code = parse_command_line(app, argc, argv)) return *code;
  CompileOptions options = compile_options_from_defines(defines);
  options.fp_mode = fp_mode_of(fp);
  bool unreadable = false, errors = false;
  for (const std::string& f : files) {
    CompileResult r = compile_file(f, options);
    std::fputs(r.format_diagnostics().c_str(), stderr);
    if (!r.ok()) {
      (r.unreadable ? unreadable : errors) = true;
    } else if (!quiet) {
      std::printf("%s: ok (%zu nodes)\n", f.c_str(), r.program->graph.size());
    }
  }
  return unreadable ? kExitFailed : errors ? kExitShaderError : kExitDone;
}

}  // namespace st
