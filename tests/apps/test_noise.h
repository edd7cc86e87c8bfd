// Deterministic values in [0, 1) for the image-filter tests (a linear congruential stream,
// the same on every platform).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace st::testing_images {

inline std::vector<float> noise(size_t count, uint32_t seed) {
  std::vector<float> v(count);
  uint32_t s = seed * 2654435761u + 12345u;
  for (float& x : v) {
    s = s * 1664525u + 1013904223u;
    x = float(s >> 8) / float(1u << 24);
  }
  return v;
}

}  // namespace st::testing_images
