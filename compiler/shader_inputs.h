// The per-pixel inputs the renderer supplies and a shader may declare as global `in`
// variables (compiler/LANGUAGE.md). The one list of them: the front end checks declarations
// against it, the renderer lays out its input planes by it (runtime/render.cpp checks its own
// plane layout against this order at compile time), and the cluster strategy's stand-in
// renderer draws values by it (compiler/passes/cluster_channels.cpp). Adding an input adds
// an entry here and the renderer's computation of its value.
#pragma once

#include <array>
#include <string>
#include <string_view>

namespace st {

struct PerPixelInput {
  const char* name;
  int components;     // float, vec2 or vec3
  bool from_hit;      // a value of the surface the camera ray hits; 0 where it misses
};

inline constexpr std::array<PerPixelInput, 8> kPerPixelInputs = {{
    {"rayOrigin", 3, false},
    {"rayDir", 3, false},
    {"hitMask", 1, true},
    {"hitPosition", 3, true},
    {"hitNormal", 3, true},
    {"hitUV", 2, true},
    {"hitDistance", 1, true},
    {"lightDir", 3, false},
}};

// The entry named `name`, or nullptr.
constexpr const PerPixelInput* find_per_pixel_input(std::string_view name) {
  for (const PerPixelInput& p : kPerPixelInputs)
    if (name == p.name) return &p;
  return nullptr;
}

// The number of float components before `name`'s first one when the inputs are laid out in
// this order, one after the other (-1 for an unknown name).
constexpr int per_pixel_input_offset(std::string_view name) {
  int offset = 0;
  for (const PerPixelInput& p : kPerPixelInputs) {
    if (name == p.name) return offset;
    offset += p.components;
  }
  return -1;
}

// "rayOrigin, rayDir, ..." for messages.
inline std::string per_pixel_input_names() {
  std::string names;
  for (const PerPixelInput& p : kPerPixelInputs) names += std::string(names.empty() ? "" : ", ") + p.name;
  return names;
}

}  // namespace st
