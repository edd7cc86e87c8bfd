// Camera and time draws of every mode of docs/REPRODUCTION.md §13, checked against the stated
// ranges and rejection rules through the Camera itself (independent of the sampler's code),
// on the distributions the suite's settings files define.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "apps/lib/shader_settings.h"
#include "runtime/camera_sampler.h"

namespace st {
namespace {

constexpr float kPi = 3.14159265f;
constexpr int kDraws = 300;

std::string settings_file(const std::string& name) { return std::string(SHADETRACE_SOURCE_DIR) + "/shaders/" + name + ".json"; }

bool in(float v, ValueRange r, float eps = 1e-4f) { return v >= r.min - eps && v <= r.max + eps; }

// Direction of the centre of the image (the ray the rejection rules are about).
glm::vec3 centre_ray(const Camera& cam, int w, int h) {
  // Regular fov maps rows to y + 1, so the centred row is h/2 - 1.
  const float row = cam.fov_mode == FovMode::Regular ? 0.5f * h - 1.0f : 0.5f * h;
  return cam.ray_direction(0.5f * w, row, w, h);
}

// Distance from point q to the line through p along unit direction d.
float distance_to_ray(glm::vec3 p, glm::vec3 d, glm::vec3 q) { return glm::length(glm::cross(q - p, d)); }

class CameraSamplerSuiteTest : public ::testing::TestWithParam<std::string> {};

TEST_P(CameraSamplerSuiteTest, DrawsRespectRangesAndRules) {
  const ShaderSettings s = load_shader_settings(settings_file(GetParam()));
  const CameraDistribution& dist = s.camera;
  for (std::string_view split_name : kCameraSplits) {
    const std::string split(split_name);
    SCOPED_TRACE(split);
    const CameraSplitRanges& r = dist.splits.at(split);
    const auto draws = sample_cameras(dist, split, kDraws, 7);
    ASSERT_EQ(draws.size(), size_t(kDraws));
    for (const CameraSample& d : draws) {
      const Camera& c = d.camera;
      ASSERT_EQ(c.fov_mode, dist.fov);
      ASSERT_GE(d.time, dist.time.min);
      ASSERT_TRUE(d.time < dist.time.max || dist.time.max == dist.time.min);
      const glm::vec3 p = c.position, ray = centre_ray(c, s.image_width, s.image_height);
      const glm::mat3 R = c.rotation();  // column-major: R[col][row]
      switch (dist.mode) {
        case CameraMode::PlaneRandom:
          ASSERT_TRUE(in(p.x, r.x) && in(p.y, r.y) && in(p.z, r.z)) << p.x << " " << p.y << " " << p.z;
          ASSERT_LT(ray.z, 0.0f) << "the centre ray must point down to the plane";
          break;
        case CameraMode::TrippyTopDown:
          ASSERT_EQ(p.x, 0.0f);
          ASSERT_EQ(p.y, 0.0f);
          ASSERT_TRUE(in(p.z, r.z));
          ASSERT_NEAR(ray.z, -1.0f, 1e-5f) << "looks straight down";
          break;
        case CameraMode::MandelbulbBox:
          ASSERT_TRUE(in(p.x, r.x) && in(p.y, r.y) && in(p.z, r.z));
          ASSERT_GT(glm::length(p), dist.min_radius);
          // Aimed at the origin + U[-j, j]^3: the centre ray passes within sqrt(3) j of it.
          ASSERT_LE(distance_to_ray(p, ray, glm::vec3(0)), std::sqrt(3.0f) * dist.look_jitter + 1e-3f);
          ASSERT_GT(glm::dot(ray, -p), 0.0f) << "faces the bulb";
          break;
        case CameraMode::Gear:
          ASSERT_TRUE(in(p.x, r.x) && in(p.y, r.y) && in(p.z, r.z));
          ASSERT_GT(std::abs(p.x), dist.min_abs_x);
          ASSERT_GT(p.y, dist.min_y);
          ASSERT_EQ(c.angles.z, 0.0f) << "no roll";
          ASSERT_LE(distance_to_ray(p, ray, dist.look_at), glm::length(dist.look_at_jitter) + 1e-3f);
          ASSERT_LT(R[1][1], 0.0f) << "image rows point down in world y";
          break;
        case CameraMode::Oceanic:
          ASSERT_TRUE(in(p.x, r.x) && in(p.y, r.y) && in(p.z, r.z));
          ASSERT_LE(R[1][1], -0.95f + 1e-5f);
          ASSERT_GE(R[2][1], -0.3f - 1e-5f);
          ASSERT_LE(R[2][1], 1e-5f);
          ASSERT_TRUE(oceanic_angles_accepted(c.angles, dist.sun_dir));
          break;
        case CameraMode::VeniceCanal: {
          const float path = p.z / 15.0f;
          ASSERT_GE(path, 0.0f);
          ASSERT_LT(path, dist.path_max + 1e-3f);
          ASSERT_NEAR(p.x, -20.0f * std::sin(0.02f * p.z) + 5.0f * std::cos(0.1f * path), 2e-3f);
          ASSERT_TRUE(in(p.y - 1.25f, r.y_offset));
          ASSERT_TRUE(c.angles.x >= -0.2f && c.angles.x <= 0.0f);
          ASSERT_TRUE(c.angles.y >= -0.5f && c.angles.y <= 0.5f);
          ASSERT_NEAR(c.angles.z, kPi, 0.2f + 1e-5f);
          ASSERT_GT(ray.z, 0.5f) << "looks along the canal";
          break;
        }
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Suite, CameraSamplerSuiteTest,
                         ::testing::Values("mandelbrot", "bricks", "trippy_heart", "mandelbulb", "gear", "oceanic",
                                           "venice", "texture_maps"));

TEST(CameraSamplerTest, PlaneDepthIsUniformInInverseZ) {
  const ShaderSettings s = load_shader_settings(settings_file("mandelbrot"));
  const ValueRange z = s.camera.splits.at("train").z;
  const auto draws = sample_cameras(s.camera, "train", 4000, 3);
  double mean_inv = 0, mean_z = 0;
  for (const CameraSample& d : draws) {
    mean_inv += 1.0 / d.camera.position.z;
    mean_z += d.camera.position.z;
  }
  mean_inv /= double(draws.size());
  mean_z /= double(draws.size());
  const double a = 1.0 / z.max, b = 1.0 / z.min;
  // 1/z ~ U[a, b]: mean (a+b)/2, std (b-a)/sqrt(12); 4000 draws -> 5 sigma is 0.023 (b-a).
  EXPECT_NEAR(mean_inv, 0.5 * (a + b), 0.025 * (b - a));
  // E[z] = ln(b/a)/(b-a), well below the midpoint of [z_min, z_max] (140 for mandelbrot).
  EXPECT_NEAR(mean_z, std::log(b / a) / (b - a), 3.0);
}

// Trippy Heart's own sampler draws the height uniformly in z (median 138 over [26, 250]),
// not in 1/z as the plane sampler does (median 47 there): views three times farther.
TEST(CameraSamplerTest, TrippyHeightIsUniformInZ) {
  const ShaderSettings s = load_shader_settings(settings_file("trippy_heart"));
  for (std::string_view split : kCameraSplits) {
    SCOPED_TRACE(std::string(split));
    const ValueRange z = s.camera.splits.at(std::string(split)).z;
    const auto draws = sample_cameras(s.camera, std::string(split), 4000, 5);
    std::vector<double> heights;
    for (const CameraSample& d : draws) heights.push_back(d.camera.position.z);
    std::sort(heights.begin(), heights.end());
    double mean = 0;
    for (double h : heights) mean += h / double(heights.size());
    // U[lo, hi]: mean and median (lo+hi)/2, std (hi-lo)/sqrt(12); 5 sigma of the mean of 4000.
    const double mid = 0.5 * (z.min + z.max), tol = 5 * (z.max - z.min) / std::sqrt(12.0 * 4000);
    EXPECT_NEAR(mean, mid, tol);
    EXPECT_NEAR(heights[heights.size() / 2], mid, 2 * tol);
    // Quartiles of a uniform draw sit at a quarter and three quarters of the range.
    EXPECT_NEAR(heights[heights.size() / 4], z.min + 0.25 * (z.max - z.min), 2 * tol);
    EXPECT_NEAR(heights[3 * heights.size() / 4], z.min + 0.75 * (z.max - z.min), 2 * tol);
  }
}

// The released test boxes of Mandel-bulb extend one axis past the training box and keep the
// other two at [-4, 4]: closer x in [3.5, 4] with y over all of [-4, 4], farther y in
// [3.5, 4] with x over all of [-4, 4]. So a part of each test split lies outside training
// in two axes at once.
TEST(CameraSamplerTest, MandelbulbTestBoxesKeepTheOtherAxesWhole) {
  const ShaderSettings s = load_shader_settings(settings_file("mandelbulb"));
  auto fraction_above = [&](const std::string& split, int axis) {
    const auto draws = sample_cameras(s.camera, split, 4000, 11);
    int n = 0;
    for (const CameraSample& d : draws) n += d.camera.position[axis] > 3.5f;
    return double(n) / double(draws.size());
  };
  EXPECT_EQ(fraction_above("test_closer", 0), 1.0);
  EXPECT_NEAR(fraction_above("test_closer", 1), 0.5 / 8.0, 0.02);
  EXPECT_EQ(fraction_above("test_farther", 1), 1.0);
  EXPECT_NEAR(fraction_above("test_farther", 0), 0.5 / 8.0, 0.02);
  EXPECT_EQ(fraction_above("train", 0), 0.0);
  EXPECT_EQ(fraction_above("train", 1), 0.0);
}

TEST(CameraSamplerTest, RegularFovRuleIsTheCentreRowPointingDown) {
  // The "regular" rule cos a2 (sin a1 H/2 + cos a1 W/2) < 0 agrees with the sign of the
  // world z of the camera ray through row H/2 - 1 (which maps to y + 1 = H/2).
  Camera cam;
  cam.fov_mode = FovMode::Regular;
  int agree = 0;
  for (int i = 0; i < 1000; ++i) {
    cam.angles = {0.37f * float(i), 0.11f * float(i * i % 97), 0.05f * float(i)};
    const bool rule = plane_camera_points_down(cam.angles, FovMode::Regular, 960, 640);
    agree += rule == (cam.ray_direction(480.0f, 319.0f, 960, 640).z < 0.0f);
  }
  EXPECT_EQ(agree, 1000);
}

TEST(CameraSamplerTest, DeterministicPrefixStableAndSplitDependent) {
  const ShaderSettings s = load_shader_settings(settings_file("gear"));
  const auto a = sample_cameras(s.camera, "train", 10, 42);
  const auto b = sample_cameras(s.camera, "train", 10, 42);
  const auto prefix = sample_cameras(s.camera, "train", 4, 42);
  const auto other_seed = sample_cameras(s.camera, "train", 10, 43);
  const auto other_split = sample_cameras(s.camera, "validation", 10, 42);
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].camera.position, b[i].camera.position);
    EXPECT_EQ(a[i].camera.angles, b[i].camera.angles);
    EXPECT_EQ(a[i].time, b[i].time);
    if (i < prefix.size()) {
      EXPECT_EQ(a[i].camera.position, prefix[i].camera.position);
    }
    EXPECT_NE(a[i].camera.position, other_seed[i].camera.position);
    EXPECT_NE(a[i].camera.position, other_split[i].camera.position);
  }
}

TEST(CameraSamplerTest, UnknownSplitAndImpossibleRangesAreErrors) {
  ShaderSettings s = load_shader_settings(settings_file("gear"));
  EXPECT_THROW(sample_cameras(s.camera, "training", 1, 0), std::invalid_argument);
  s.camera.splits.at("train").x = {-0.2f, 0.2f};  // never |x| > 0.3
  try {
    sample_cameras(s.camera, "train", 1, 0);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no gear camera accepted"), std::string::npos) << e.what();
  }
}

TEST(CameraSamplerTest, OceanicKeepsTheReferenceScore) {
  // The score's first term is L.x (s1 s3 + c1 + s2 + c3), a typo of the rotation's R[0][2]
  // kept on purpose; this recomputes the three rules from the formulas of docs/REPRODUCTION.md §13.
  const glm::vec3 sun{0.10644926f, 0.26612315f, 0.95804333f};
  // a1 = pi: rows point down and the camera looks straight down, but the score is -L.z.
  EXPECT_FALSE(oceanic_angles_accepted({kPi, 0.0f, 0.0f}, sun));
  int accepted = 0;
  uint64_t state = 12345;
  auto next_angle = [&state] {  // 64-bit LCG, top bits -> [0, 2pi)
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return float(double(state >> 11) * (1.0 / 9007199254740992.0) * 2.0 * kPi);
  };
  for (int i = 0; i < 200000; ++i) {
    const glm::vec3 a{next_angle(), next_angle(), next_angle()};
    const double s1 = std::sin(double(a.x)), c1 = std::cos(double(a.x)), s2 = std::sin(double(a.y));
    const double c2 = std::cos(double(a.y)), s3 = std::sin(double(a.z)), c3 = std::cos(double(a.z));
    const double score = sun.x * (s1 * s3 + c1 + s2 + c3) + sun.y * (-s1 * c3 + c1 * s2 * s3) + sun.z * c1 * c2;
    const double r11 = s1 * s2 * s3 + c1 * c3, r12 = c1 * s2 * s3 - s1 * c3;
    const bool expected = r11 <= -0.95 && r12 >= -0.3 && r12 <= 0.0 && score > 0.85;
    ASSERT_EQ(oceanic_angles_accepted(a, sun), expected) << i;
    accepted += expected;
  }
  EXPECT_GT(accepted, 0);
}

}  // namespace
}  // namespace st
