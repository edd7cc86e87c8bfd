// Command-line parsing shared by the apps: usage errors exit 2 in every command (CLI11's own
// exit codes are 105 and up, which scripts cannot tell from a failed run); --help exits 0.
#pragma once

#include <optional>

#include <CLI/CLI.hpp>

namespace st {

// Parses argv into app. Returns the exit code when the command should stop now (after
// --help, or a usage error CLI11 has printed), nothing when it should go on.
inline std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  return std::nullopt;
}

}  // namespace st
