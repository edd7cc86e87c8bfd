#include "runtime/camera.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "runtime/vmath.h"

namespace st {

glm::mat3 Camera::rotation() const {
  const float s1 = std::sin(angles.x), c1 = std::cos(angles.x);
  const float s2 = std::sin(angles.y), c2 = std::cos(angles.y);
  const float s3 = std::sin(angles.z), c3 = std::cos(angles.z);
  // Row-major as written in docs/REPRODUCTION.md §11; glm is column-major, so transpose.
  glm::mat3 rows(c2 * c3, s1 * s2 * c3 - c1 * s3, c1 * s2 * c3 + s1 * s3,  //
                 c2 * s3, s1 * s2 * s3 + c1 * c3, c1 * s2 * s3 - s1 * c3,  //
                 -s2, s1 * c2, c1 * c2);
  return glm::transpose(rows);
}

glm::vec3 Camera::ray_direction(float x, float y, int width, int height) const {
  return ray_direction(x, y, width, height, rotation());
}

namespace {

// Everything of a ray direction that does not depend on the sample: the camera-space
// direction is (x - hw, y + y_shift, focal) in every mode.
struct DirectionSetup {
  float hw, y_shift, focal;
  bool swap_xz;
};

DirectionSetup direction_setup(const Camera& c, int width, int height) {
  const float hw = 0.5f * static_cast<float>(width), hh = 0.5f * static_cast<float>(height);
  switch (c.fov_mode) {
    case FovMode::Regular: return {hw, 1.0f, hw, false};
    case FovMode::Small: return {hw, -hh, 1.73f * hw, false};  // y + (-hh) is y - hh, bit for bit
    case FovMode::SmallSeparable: return {hw, -hh, 1.73f * hw, true};
    case FovMode::Degrees: return {hw, -hh, hw / std::tan(0.5f * glm::radians(c.fov_degrees)), false};
  }
  return {hw, -hh, hw, false};
}

// glm::normalize then r * d, written out in glm's order of operations (dot products
// (x + y) + z, inversesqrt as 1 / sqrt), so the scalar and row paths round alike.
inline glm::vec3 finish_direction(float dx, float dy, float dz, float inv_length, bool swap_xz, const glm::mat3& r) {
  float nx = dx * inv_length, ny = dy * inv_length, nz = dz * inv_length;
  if (swap_xz) std::swap(nx, nz);
  return {r[0][0] * nx + r[1][0] * ny + r[2][0] * nz, r[0][1] * nx + r[1][1] * ny + r[2][1] * nz,
          r[0][2] * nx + r[1][2] * ny + r[2][2] * nz};
}

}  // namespace

glm::vec3 Camera::ray_direction(float x, float y, int width, int height, const glm::mat3& r) const {
  const DirectionSetup s = direction_setup(*this, width, height);
  const float dx = x - s.hw, dy = y + s.y_shift, dz = s.focal;
  return finish_direction(dx, dy, dz, 1.0f / std::sqrt(dx * dx + dy * dy + dz * dz), s.swap_xz, r);
}

void Camera::ray_directions(const float* x, const float* y, size_t count, int width, int height,
                            const glm::mat3& r, float* out_x, float* out_y, float* out_z) const {
  const DirectionSetup s = direction_setup(*this, width, height);
  // Blocks: squared lengths, their square roots (vm::sqrt, IEEE like std::sqrt, which does
  // not vectorise: errno), then the rest.
  constexpr size_t kBlock = 256;
  float length[kBlock];
  for (size_t start = 0; start < count; start += kBlock) {
    const size_t n = std::min(kBlock, count - start);
    for (size_t i = 0; i < n; ++i) {
      const float dx = x[start + i] - s.hw, dy = y[start + i] + s.y_shift;
      length[i] = dx * dx + dy * dy + s.focal * s.focal;
    }
    vm::sqrt(length, length, n);
    for (size_t i = 0; i < n; ++i) {
      const glm::vec3 d = finish_direction(x[start + i] - s.hw, y[start + i] + s.y_shift, s.focal,
                                           1.0f / length[i], s.swap_xz, r);
      out_x[start + i] = d.x;
      out_y[start + i] = d.y;
      out_z[start + i] = d.z;
    }
  }
}

}  // namespace st
