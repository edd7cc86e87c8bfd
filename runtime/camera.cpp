#include "runtime/camera.h"

#include <cmath>

namespace st {

glm::mat3 Camera::rotation() const {
  const float s1 = std::sin(angles.x), c1 = std::cos(angles.x);
  const float s2 = std::sin(angles.y), c2 = std::cos(angles.y);
  const float s3 = std::sin(angles.z), c3 = std::cos(angles.z);
  // Row-major as written in REFERENCE_IMPL.md §2.3; glm is column-major, so transpose.
  glm::mat3 rows(c2 * c3, s1 * s2 * c3 - c1 * s3, c1 * s2 * c3 + s1 * s3,  //
                 c2 * s3, s1 * s2 * s3 + c1 * c3, c1 * s2 * s3 - s1 * c3,  //
                 -s2, s1 * c2, c1 * c2);
  return glm::transpose(rows);
}

glm::vec3 Camera::ray_direction(float x, float y, int width, int height) const {
  return ray_direction(x, y, width, height, rotation());
}

glm::vec3 Camera::ray_direction(float x, float y, int width, int height, const glm::mat3& r) const {
  const float hw = 0.5f * static_cast<float>(width), hh = 0.5f * static_cast<float>(height);
  glm::vec3 d;
  switch (fov_mode) {
    case FovMode::Regular: d = {x - hw, y + 1.0f, hw}; break;
    case FovMode::Small:
    case FovMode::SmallSeparable: d = {x - hw, y - hh, 1.73f * hw}; break;
    case FovMode::Degrees:
      d = {x - hw, y - hh, hw / std::tan(0.5f * glm::radians(fov_degrees))};
      break;
  }
  d = glm::normalize(d);
  if (fov_mode == FovMode::SmallSeparable) d = {d.z, d.y, d.x};
  return r * d;
}

}  // namespace st
