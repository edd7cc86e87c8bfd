// shadec: compile a shader, explain its trace, render it.
#include <cstdio>
#include <cstring>
#include <string_view>

#include "apps/shadec/commands.h"

namespace {

constexpr const char* kUsage =
    "usage: shadec <command> [options]\n"
    "commands:\n"
    "  check FILE...          compile and print diagnostics; exit 0 when clean\n"
    "  info FILE              graph statistics, loops, trace lengths (--graph, --dot, --manifest)\n"
    "  render FILE -o OUT.exr render colour, aux features and the trace to a multi-channel EXR\n"
    "  simplify FILE -o OUT.glsl --budget F\n"
    "                         a cheaper shader close to the original (loop cuts, fitted surrogates)\n"
    "  simulate FILE -o OUT.csv\n"
    "                         run a simulation program (shaders/boids.glsl) and write its states\n"
    "run 'shadec <command> --help' for the options of a command\n";

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
    std::fputs(kUsage, argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  std::string_view cmd = argv[1];
  if (cmd == "check") return st::shadec_check(argc - 1, argv + 1);
  if (cmd == "info") return st::shadec_info(argc - 1, argv + 1);
  if (cmd == "render") return st::shadec_render(argc - 1, argv + 1);
  if (cmd == "simplify") return st::shadec_simplify(argc - 1, argv + 1);
  if (cmd == "simulate") return st::shadec_simulate(argc - 1, argv + 1);
  std::fprintf(stderr, "shadec: unknown command '%s'\n%s", argv[1], kUsage);
  return 2;
}
