// Pinhole camera rays: the row form equals the per-sample form bit for bit, and both are
// glm's normalize and matrix product (the formula the reference implementation states).
#include "runtime/camera.h"

#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <vector>

namespace st {
namespace {

// Camera::ray_direction as first written, with glm.
glm::vec3 glm_ray_direction(const Camera& c, float x, float y, int width, int height) {
  const float hw = 0.5f * float(width), hh = 0.5f * float(height);
  glm::vec3 d;
  switch (c.fov_mode) {
    case FovMode::Regular: d = {x - hw, y + 1.0f, hw}; break;
    case FovMode::Small:
    case FovMode::SmallSeparable: d = {x - hw, y - hh, 1.73f * hw}; break;
    case FovMode::Degrees: d = {x - hw, y - hh, hw / std::tan(0.5f * glm::radians(c.fov_degrees))}; break;
  }
  d = glm::normalize(d);
  if (c.fov_mode == FovMode::SmallSeparable) d = {d.z, d.y, d.x};
  return c.rotation() * d;
}

TEST(Camera, RowDirectionsEqualPerSampleDirectionsAndGlm) {
  const size_t n = 600;  // more than one internal block
  std::vector<float> x(n), y(n), dx(n), dy(n), dz(n);
  for (size_t i = 0; i < n; ++i) {
    x[i] = float(int(i % 75) - 16) + 0.37f * float(i % 7);  // margins: outside [0, 40)
    y[i] = float(int(i / 75) - 3) - 0.21f * float(i % 5);
  }
  for (FovMode mode : {FovMode::Regular, FovMode::Small, FovMode::SmallSeparable, FovMode::Degrees}) {
    Camera c;
    c.position = {1, 2, 3};
    c.angles = {0.3f, -1.1f, 2.5f};
    c.fov_mode = mode;
    c.fov_degrees = 47.0f;
    c.ray_directions(x.data(), y.data(), n, 40, 30, c.rotation(), dx.data(), dy.data(), dz.data());
    for (size_t i = 0; i < n; ++i) {
      const glm::vec3 one = c.ray_direction(x[i], y[i], 40, 30), ref = glm_ray_direction(c, x[i], y[i], 40, 30);
      for (int k = 0; k < 3; ++k) ASSERT_EQ(std::bit_cast<uint32_t>(one[k]), std::bit_cast<uint32_t>(ref[k])) << i;
      ASSERT_EQ(std::bit_cast<uint32_t>(dx[i]), std::bit_cast<uint32_t>(one.x)) << int(mode) << " " << i;
      ASSERT_EQ(std::bit_cast<uint32_t>(dy[i]), std::bit_cast<uint32_t>(one.y)) << int(mode) << " " << i;
      ASSERT_EQ(std::bit_cast<uint32_t>(dz[i]), std::bit_cast<uint32_t>(one.z)) << int(mode) << " " << i;
    }
  }
}

}  // namespace
}  // namespace st
