#include "runtime/camera_sampler.h"

#include <cmath>
#include <stdexcept>

namespace st {

namespace {

constexpr double kTwoPi = 6.283185307179586;
constexpr int kMaxTries = 1'000'000;

uint64_t mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

uint64_t hash_name(std::string_view s) {
  uint64_t h = 0xcbf29ce484222325ull;  // FNV-1a
  for (char c : s) h = (h ^ uint8_t(c)) * 0x100000001b3ull;
  return h;
}

// A SplitMix64 stream per draw: the same (seed, split, index) always gives the same camera,
// independent of the standard library's distribution implementations.
class DrawRng {
 public:
  DrawRng(uint64_t seed, std::string_view split, int index)
      : state_(mix64(seed ^ mix64(hash_name(split) ^ mix64(uint64_t(index))))) {}
  double uniform() {  // [0, 1)
    state_ += 0x9e3779b97f4a7c15ull;
    return double(mix64(state_) >> 11) * (1.0 / 9007199254740992.0);
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  double uniform(ValueRange r) { return uniform(r.min, r.max); }
  double angle() { return uniform(0.0, kTwoPi); }
  // z with 1/z uniform between 1/max and 1/min (the reference's plane sampler).
  double inverse_uniform(ValueRange r) { return 1.0 / uniform(1.0 / r.max, 1.0 / r.min); }

 private:
  uint64_t state_;
};

// Euler angles of a small-fov camera (forward = R's third column) looking along unit
// direction (d, e, f) with no roll, image rows pointing down in world (the Gear recipe).
glm::vec3 look_along_no_roll(glm::dvec3 dir) {
  const double h = std::sqrt(dir.x * dir.x + dir.z * dir.z);
  return glm::vec3(float(std::atan2(-dir.y, -h)), float(std::atan2(-dir.x / h, -dir.z / h)), 0.0f);
}

// Angles (a1 = roll, a2, a3) of a separable-fov camera (forward = R's first column).
glm::vec3 look_along_separable(glm::dvec3 dir, double roll) {
  const double a3 = std::atan2(dir.y, dir.x);
  const double a2 = std::atan2(-dir.z, dir.x / std::cos(a3));
  return glm::vec3(float(roll), float(a2), float(a3));
}

[[noreturn]] void give_up(CameraMode mode) {
  throw std::runtime_error("camera sampler: no " + std::string(camera_mode_name(mode)) + " camera accepted in " +
                           std::to_string(kMaxTries) + " draws (check the ranges in the settings)");
}

Camera draw_camera(const CameraDistribution& dist, const CameraSplitRanges& r, DrawRng& rng) {
  Camera cam;
  cam.fov_mode = dist.fov;
  switch (dist.mode) {
    case CameraMode::PlaneRandom: {
      cam.position = {float(rng.uniform(r.x)), float(rng.uniform(r.y)), float(rng.inverse_uniform(r.z))};
      for (int i = 0;; ++i) {
        if (i == kMaxTries) give_up(dist.mode);
        cam.angles = {float(rng.angle()), float(rng.angle()), float(rng.angle())};
        if (plane_camera_points_down(cam.angles, dist.fov, dist.image_width, dist.image_height)) break;
      }
      return cam;
    }
    case CameraMode::TrippyTopDown:  // its own sampler: uniform in z, unlike the plane sampler
      cam.position = {0.0f, 0.0f, float(rng.uniform(r.z))};
      cam.angles = {float(kTwoPi / 2), 0.0f, float(rng.angle())};
      return cam;
    case CameraMode::MandelbulbBox: {
      glm::dvec3 p;
      for (int i = 0;; ++i) {
        if (i == kMaxTries) give_up(dist.mode);
        p = {rng.uniform(r.x), rng.uniform(r.y), rng.uniform(r.z)};
        if (glm::length(p) > dist.min_radius) break;
      }
      const double j = dist.look_jitter;
      const glm::dvec3 target{rng.uniform(-j, j), rng.uniform(-j, j), rng.uniform(-j, j)};
      cam.position = glm::vec3(p);
      cam.angles = look_along_separable(glm::normalize(target - p), rng.angle());
      return cam;
    }
    case CameraMode::Gear: {
      glm::dvec3 p;
      for (int i = 0;; ++i) {
        if (i == kMaxTries) give_up(dist.mode);
        p = {rng.uniform(r.x), rng.uniform(r.y), rng.uniform(r.z)};
        if (std::abs(p.x) > dist.min_abs_x && p.y > dist.min_y) break;
      }
      const glm::dvec3 jit(dist.look_at_jitter);
      const glm::dvec3 target = glm::dvec3(dist.look_at) + glm::dvec3(rng.uniform(-jit.x, jit.x),
                                                                      rng.uniform(-jit.y, jit.y),
                                                                      rng.uniform(-jit.z, jit.z));
      cam.position = glm::vec3(p);
      cam.angles = look_along_no_roll(glm::normalize(target - p));
      return cam;
    }
    case CameraMode::Oceanic: {
      cam.position = {float(rng.uniform(r.x)), float(rng.uniform(r.y)), float(rng.uniform(r.z))};
      for (int i = 0;; ++i) {
        if (i == kMaxTries) give_up(dist.mode);
        cam.angles = {float(rng.angle()), float(rng.angle()), float(rng.angle())};
        if (oceanic_angles_accepted(cam.angles, dist.sun_dir)) break;
      }
      return cam;
    }
    case CameraMode::VeniceCanal: {
      const double s = rng.uniform(0.0, dist.path_max);
      const double z = 15.0 * s;
      const double x = -20.0 * std::sin(0.02 * z) + 5.0 * std::cos(0.1 * s);
      const double y = 1.25 + rng.uniform(r.y_offset);
      cam.position = {float(x), float(y), float(z)};
      const double a1 = -rng.uniform(0.0, 0.2), a2 = rng.uniform(-0.5, 0.5);
      const double a3 = kTwoPi / 2 + rng.uniform(-0.2, 0.2);
      cam.angles = {float(a1), float(a2), float(a3)};
      return cam;
    }
  }
  throw std::logic_error("camera sampler: unknown mode");
}

}  // namespace

bool plane_camera_points_down(const glm::vec3& angles, FovMode fov, int width, int height) {
  const double c1 = std::cos(double(angles.x)), s1 = std::sin(double(angles.x));
  const double c2 = std::cos(double(angles.y));
  if (fov == FovMode::Regular) return c2 * (s1 * height / 2.0 + c1 * width / 2.0) < 0;
  return c1 * c2 < 0;
}

bool oceanic_angles_accepted(const glm::vec3& angles, const glm::vec3& sun) {
  const double s1 = std::sin(double(angles.x)), c1 = std::cos(double(angles.x));
  const double s2 = std::sin(double(angles.y)), c2 = std::cos(double(angles.y));
  const double s3 = std::sin(double(angles.z)), c3 = std::cos(double(angles.z));
  const double r11 = s1 * s2 * s3 + c1 * c3;  // image rows in world y
  const double r12 = c1 * s2 * s3 - s1 * c3;  // forward in world y
  // The reference's score: its first term sums where the rotation's R[0][2] multiplies;
  // kept, since it defines the distribution of the paper's Oceanic views.
  const double score = sun.x * (s1 * s3 + c1 + s2 + c3) + sun.y * (-s1 * c3 + c1 * s2 * s3) + sun.z * c1 * c2;
  return r11 <= -0.95 && r12 >= -0.3 && r12 <= 0.0 && score > 0.85;
}

std::vector<CameraSample> sample_cameras(const CameraDistribution& distribution, const std::string& split,
                                         int count, uint64_t seed) {
  const auto it = distribution.splits.find(split);
  if (it == distribution.splits.end())
    throw std::invalid_argument("camera sampler: no split '" + split + "' in the camera distribution");
  if (count < 0) throw std::invalid_argument("camera sampler: negative count");
  std::vector<CameraSample> samples;
  samples.reserve(size_t(count));
  for (int i = 0; i < count; ++i) {
    DrawRng rng(seed, split, i);
    CameraSample sample;
    sample.camera = draw_camera(distribution, it->second, rng);
    sample.time = float(rng.uniform(distribution.time));
    if (sample.time >= distribution.time.max && distribution.time.max > distribution.time.min)
      sample.time = std::nextafter(distribution.time.max, distribution.time.min);  // keep [min, max)
    samples.push_back(sample);
  }
  return samples;
}

std::string_view camera_mode_name(CameraMode mode) {
  switch (mode) {
    case CameraMode::PlaneRandom: return "plane_random";
    case CameraMode::TrippyTopDown: return "trippy_topdown";
    case CameraMode::MandelbulbBox: return "mandelbulb_box";
    case CameraMode::Gear: return "gear";
    case CameraMode::Oceanic: return "oceanic";
    case CameraMode::VeniceCanal: return "venice_canal";
  }
  return "?";
}

bool parse_camera_mode(std::string_view name, CameraMode& mode) {
  for (CameraMode m : {CameraMode::PlaneRandom, CameraMode::TrippyTopDown, CameraMode::MandelbulbBox,
                       CameraMode::Gear, CameraMode::Oceanic, CameraMode::VeniceCanal})
    if (camera_mode_name(m) == name) {
      mode = m;
      return true;
    }
  return false;
}

}  // namespace st
