// Pinhole camera of the reference implementation (docs/REPRODUCTION.md §11), plus a plain
// field-of-view mode for user shaders.
#pragma once

#include <cstddef>

#include <glm/glm.hpp>

namespace st {

enum class FovMode {
  Regular,         // d = (x - W/2, y + 1, W/2): 90 degrees horizontal, rows not centred (bricks)
  Small,           // d = (x - W/2, y - H/2, 1.73 W/2): about 60 degrees horizontal
  SmallSeparable,  // Small, then r = R (d.z, d.y, d.x) (mandelbulb)
  Degrees,         // d = (x - W/2, y - H/2, (W/2) / tan(fov/2))
};

struct Camera {
  glm::vec3 position{0.0f};
  glm::vec3 angles{0.0f};  // (a1, a2, a3): R = Rz(a3) Ry(a2) Rx(a1)
  FovMode fov_mode = FovMode::Small;
  float fov_degrees = 60.0f;  // Degrees mode only

  glm::mat3 rotation() const;
  // World-space normalised ray direction through image coordinates (x, y) of a W x H
  // image (x: column, y: row, both in pixels, no half-pixel offset).
  glm::vec3 ray_direction(float x, float y, int width, int height) const;
  // The same with rotation() computed once by the caller (renderers call this per sample).
  glm::vec3 ray_direction(float x, float y, int width, int height, const glm::mat3& rotation) const;
  // ray_direction for samples (x[i], y[i]), i < count, into (dx[i], dy[i], dz[i]): the same
  // values bit for bit, in loops that vectorise (the renderer's per-row path).
  void ray_directions(const float* x, const float* y, size_t count, int width, int height,
                      const glm::mat3& rotation, float* dx, float* dy, float* dz) const;
};

}  // namespace st
