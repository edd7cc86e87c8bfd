// What every command shares at its edges: the command line and the exit status.
//
// Exit status, the same in every app (README, "Exit codes"):
//   0  done
//   1  the work failed: a file missing, unreadable, damaged or refused, a run that could not finish
//   2  usage: an unknown option, a missing or malformed value (CLI11's own codes, 105 and up,
//      could not be told from a failed run by a script)
//   3  the shader does not compile (its diagnostics are printed as they are)
#pragma once

#include <cstdio>
#include <new>
#include <optional>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include "compiler/compile.h"

namespace st {

enum ExitStatus : int { kExitDone = 0, kExitFailed = 1, kExitUsage = 2, kExitShaderError = 3 };

// A command line that parsed but says something the command cannot do (exit 2).
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A shader with compile errors; what() is its formatted diagnostics (exit 3).
struct ShaderError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A failed compile_file as an exception: ShaderError for a shader with errors, a plain
// std::runtime_error (exit 1) for a file that could not be read.
[[noreturn]] inline void throw_compile_failure(const CompileResult& r) {
  if (r.unreadable) throw std::runtime_error(r.diagnostics.empty() ? "cannot read the shader" : r.diagnostics[0].message);
  throw ShaderError(r.format_diagnostics());
}

// Parses argv into app. Returns the exit status when the command should stop now (after
// --help, or a usage error CLI11 has printed), nothing when it should go on.
inline std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitDone : kExitUsage;
  }
  return std::nullopt;
}

// Runs a command's body and turns what it throws into one message on stderr ("NAME: error:
// ...", diagnostics as they are) and the exit status of its kind.
// A message that already says "FILE:LINE: error: ..." is printed as it is.
template <typename Body>
int run_command(const char* name, Body&& body) {
  const auto print = [name](const std::string& what) {
    if (what.find(": error: ") != std::string::npos)
      std::fprintf(stderr, "%s%s", what.c_str(), !what.empty() && what.back() == '\n' ? "" : "\n");
    else
      std::fprintf(stderr, "%s: error: %s\n", name, what.c_str());
  };
  try {
    return body();
  } catch (const UsageError& e) {
    print(e.what());
    return kExitUsage;
  } catch (const ShaderError& e) {
    print(e.what());
    return kExitShaderError;
  } catch (const std::bad_alloc&) {
    print("out of memory");
  } catch (const std::exception& e) {
    print(e.what());
  }
  return kExitFailed;
}

}  // namespace st
