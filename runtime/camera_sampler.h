// Random cameras and times for datasets: every camera mode of the reference implementation
// (docs/REPRODUCTION.md §13), per split, deterministic from a seed. The ranges come from
// shaders/<name>.json (apps/lib/shader_settings.h parses them into a CameraDistribution).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

#include "runtime/camera.h"

namespace st {

enum class CameraMode {
  PlaneRandom,    // x, y ~ U; z uniform in 1/z; Euler angles ~ U[0, 2pi) until the centre ray points down
  TrippyTopDown,  // (0, 0, z), z uniform in z, looking straight down, random roll
  MandelbulbBox,  // uniform in a box outside a sphere, looking at the origin + jitter, random roll
  Gear,           // uniform in a box, |x| and y bounded below, looking at a jittered point, no roll
  Oceanic,        // uniform in a box; angles rejected by the reference's three tests (typo kept)
  VeniceCanal,    // on the canal path at a random path parameter, small random angles
};

struct ValueRange {
  float min = 0, max = 0;
};

// The ranges of one split; which fields a mode reads is listed at CameraDistribution.
struct CameraSplitRanges {
  ValueRange x, y, z;  // position box (z alone for TrippyTopDown)
  ValueRange y_offset;  // VeniceCanal: added to the path height
};

// Split names, in the order datasets list them.
inline constexpr std::string_view kCameraSplits[] = {"train", "validation", "test_similar", "test_closer",
                                                     "test_farther"};

struct CameraDistribution {
  CameraMode mode = CameraMode::PlaneRandom;
  FovMode fov = FovMode::Small;
  int image_width = 960, image_height = 640;  // the PlaneRandom "regular" rejection uses them
  ValueRange time{0, 1};                      // U[min, max)
  std::map<std::string, CameraSplitRanges, std::less<>> splits;
  // Mode constants (defaults are the reference's).
  float min_radius = 1.8f;                         // MandelbulbBox: rejected if |p| <= this
  float look_jitter = 0.4f;                        // MandelbulbBox: target ~ U[-j, j]^3
  glm::vec3 look_at{0.0f, 0.4f, 0.0f};             // Gear
  glm::vec3 look_at_jitter{0.2f, 0.2f, 0.07f};     // Gear: target = look_at + U[-j, j] per axis
  float min_abs_x = 0.3f, min_y = 0.8f;            // Gear: accepted iff |x| > min_abs_x and y > min_y
  glm::vec3 sun_dir{0.10644926f, 0.26612315f, 0.95804333f};  // Oceanic sun-visibility score
  float path_max = 314.159265f;                    // VeniceCanal: path parameter s ~ U[0, path_max)
};

struct CameraSample {
  Camera camera;
  float time = 0;
};

// `count` draws for `split` (one of kCameraSplits, present in the distribution). Draw i
// depends only on (seed, split, i), so a larger count extends a smaller one. Throws
// std::invalid_argument for an unknown split and std::runtime_error when a rejection loop
// accepts nothing in a million tries (ranges that cannot satisfy the mode's rules).
std::vector<CameraSample> sample_cameras(const CameraDistribution& distribution, const std::string& split,
                                         int count, uint64_t seed);

// "plane_random", "trippy_topdown", "mandelbulb_box", "gear", "oceanic", "venice_canal".
std::string_view camera_mode_name(CameraMode mode);
bool parse_camera_mode(std::string_view name, CameraMode& mode);  // false if unknown

// The acceptance rules, exposed so tests can check every draw against them.
bool plane_camera_points_down(const glm::vec3& angles, FovMode fov, int width, int height);
bool oceanic_angles_accepted(const glm::vec3& angles, const glm::vec3& sun_dir);

}  // namespace st
