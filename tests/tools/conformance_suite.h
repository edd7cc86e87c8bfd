// What the two Mesa conformance tests (interpreter and whole renderer) share: the bar of
// issues 2 and 3, the shaders under shaders/conformance/, and where mesa_render is built.
// Include only from test files (needs SHADETRACE_SOURCE_DIR / SHADETRACE_BINARY_DIR).
#pragma once

#include <algorithm>
#include <array>
#include <fstream>
#include <sstream>
#include <filesystem>
#include <string>
#include <vector>

#include "compiler/ir.h"

namespace st::tools {

inline constexpr float kConformanceTolerance = 2e-3f;     // per channel, against llvmpipe
inline constexpr double kConformanceBarWithoutSineHash = 0.99;
inline constexpr float kConformanceTime = 1.7f;           // a non-trivial iTime, the same for Mesa and us

inline std::string mesa_render_binary() { return std::string(SHADETRACE_BINARY_DIR) + "/tests/tools/mesa_render"; }

// A shader that takes derivatives (it reads the quad parity, compiler/ir.h) is compared on
// whole pixels only: Mesa's 2x2 quads of a strided grid are pixels far apart.
inline bool takes_derivatives(const Program& program) {
  for (const InputSlot& slot : program.inputs)
    if (slot.kind == InputKind::QuadParity) return true;
  return false;
}

// The textures a conformance shader reads, from its header comment's "Textures:" line, e.g.
// "// Textures: iChannel0=shaders/textures/tiles.png" (paths from the repository root, one
// binding per channel, separated by spaces): index N holds iChannelN's absolute path or "".
inline std::array<std::string, 4> declared_textures(const std::string& shader_path) {
  std::array<std::string, 4> textures;
  std::ifstream in(shader_path);
  std::string line;
  for (int n = 0; n < 20 && std::getline(in, line); ++n) {
    const size_t at = line.find("Textures:");
    if (at == std::string::npos) continue;
    std::istringstream words(line.substr(at + 9));
    for (std::string w; words >> w;)
      if (w.size() > 10 && w.rfind("iChannel", 0) == 0 && w[8] >= '0' && w[8] <= '3' && w[9] == '=')
        textures[size_t(w[8] - '0')] = std::string(SHADETRACE_SOURCE_DIR) + "/" + w.substr(10);
  }
  return textures;
}

// A conformance shader written to show Mesa's floating-point rewrites (docs/MESA_FP.md) says
// so in a header comment, "Mesa's floating point: yes": strict evaluation is expected to
// differ from Mesa there, so such a shader is held to the conformance bar in FpMode::Mesa.
inline bool shows_mesa_fp(const std::string& shader_path) {
  std::ifstream in(shader_path);
  std::string line;
  for (int n = 0; n < 20 && std::getline(in, line); ++n)
    if (line.find("Mesa's floating point: yes") != std::string::npos) return true;
  return false;
}

inline std::vector<std::string> conformance_shaders() {
  std::vector<std::string> paths;
  const std::filesystem::path dir = std::filesystem::path(SHADETRACE_SOURCE_DIR) / "shaders" / "conformance";
  if (std::filesystem::is_directory(dir))
    for (const auto& entry : std::filesystem::directory_iterator(dir))
      if (entry.path().extension() == ".glsl") paths.push_back(entry.path().string());
  std::sort(paths.begin(), paths.end());
  return paths;
}

}  // namespace st::tools
