// shadec check FILE...: compile each shader and print its diagnostics; exit 0 when all
// compile cleanly, 1 when any has an error, 2 on bad usage.
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "apps/lib/shadec_commands.h"
#include "compiler/compile.h"

namespace st {

int shadec_check(int argc, char** argv) {
  CLI::App app{"Compile shaders and report diagnostics (exit 0 when clean)", "shadec check"};
  std::vector<std::string> files;
  std::vector<std::string> defines;
  bool quiet = false;
  app.add_option("files", files, "shader files (.glsl)")->required();
  app.add_option("-D,--define", defines, "preprocessor definition NAME or NAME=VALUE");
  app.add_flag("-q,--quiet", quiet, "print nothing for shaders that compile cleanly");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  CompileOptions options;
  for (const std::string& d : defines) {
    size_t eq = d.find('=');
    options.defines.emplace_back(d.substr(0, eq), eq == std::string::npos ? "1" : d.substr(eq + 1));
  }
  int failed = 0;
  for (const std::string& f : files) {
    CompileResult r = compile_file(f, options);
    std::fputs(r.format_diagnostics().c_str(), stderr);
    if (!r.ok()) {
      ++failed;
    } else if (!quiet) {
      std::printf("%s: ok (%zu nodes)\n", f.c_str(), r.program->graph.size());
    }
  }
  return failed ? 1 : 0;
}

}  // namespace st
