// What the two Mesa conformance tests (interpreter and whole renderer) share: the bar of
// issues 2 and 3, the shaders under shaders/conformance/, and where mesa_render is built.
// Include only from test files (needs SHADETRACE_SOURCE_DIR / SHADETRACE_BINARY_DIR).
#pragma once

#include <algorithm>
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
