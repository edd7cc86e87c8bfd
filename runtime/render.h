// The renderer: camera + geometry + jittered sampling around the Executor, producing a
// Frame of colour, auxiliary features, trace planes and the jitter values.
//
// Pixel conventions (one place, so every consumer agrees):
// - Frame planes are row-major with row 0 at the TOP of the image (EXR/PNG order).
// - Sample k of window pixel (column x, row y) in image coordinates draws n1, n2 ~ N(0,1)
//   from the counter-based RNG (runtime/rng.h) keyed by (seed, frame, pixel_index(x, y), k)
//   (margins included: negative and out-of-image pixels have their own keys, so a sample
//   does not depend on the window). A 1-spp render uses k = 0; an S-spp reference uses
//   k = 0..S-1, so use a different seed for an input and its reference.
// - Camera rays use the reference implementation's convention (docs/REPRODUCTION.md §10, §11):
//   image coordinates (x + sigma*n1, y + sigma*n2), no half-pixel offset.
// - fragCoord follows GLSL/Mesa (gl_FragCoord at pixel centres, y up):
//   fragCoord = (x + 0.5 + sigma*n1, image_height - y - 0.5 - sigma*n2). With sigma = 0 it is
//   exactly what Mesa's gl_FragCoord is for that pixel when the image is read top-down.
//   Each "a + sigma*n" above is computed as one std::fma(sigma, n, a) in float, with
//   a = float(x) + 0.5f and float(image_height - y) - 0.5f (and -sigma for the y component).
// - Uniforms: iResolution = (image_width, image_height, 1), iTime = time, iFrame = frame,
//   iTimeDelta = 1/60, iMouse = 0, iChannelResolution[i] = size of the bound texture.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "compiler/ir.h"
#include "runtime/camera.h"
#include "runtime/executor.h"

namespace st {

enum class GeometryKind { None, Plane, Sphere, Mesh };

struct GeometrySettings {
  GeometryKind kind = GeometryKind::None;
  glm::vec3 plane_normal{0, 0, 1};
  float plane_offset = 0;  // plane: dot(plane_normal, p) = plane_offset
  glm::vec3 sphere_center{0};
  float sphere_radius = 1;
  std::string mesh_path;  // OBJ file
};

struct SceneSettings {
  GeometrySettings geometry;
  glm::vec3 light_dir = glm::normalize(glm::vec3(0.3f, 0.8f, 1.0f));
  std::array<std::string, 4> textures;  // iChannel file paths, "" = unbound
};

struct RenderRequest {
  int image_width = 960, image_height = 640;  // the full image (camera and fragCoord use these)
  int x0 = 0, y0 = 0, width = 960, height = 640;  // window to evaluate, in image pixels; may
                                                  // extend past the image (margin)
  int spp = 1;
  float sigma = 0.3f;  // Gaussian sub-pixel jitter, std dev in pixels
  uint64_t seed = 0;
  int frame = 0;  // RNG key: (seed, frame, pixel, sample index)
  float time = 0;
  Camera camera;
  bool trace = true;            // write trace planes (spp must be 1 with trace)
  bool jitter_channels = true;  // add the two standard-normal jitter values as 2 planes
  int threads = 0;
  // Additions to the agreed interface (results never depend on them):
  int rows_per_pass = 0;  // rows of the window per executor call (0: automatic); bounds the
                          // memory of per-pixel inputs and gives progress its granularity
  size_t chunk = 0;       // executor samples per work item (0: the executor's default)
  std::function<void(double)> progress;  // called with the fraction done (0..1], may be empty
  // With trace: the trace planes written where the caller says instead of into
  // Frame::trace (which then stays empty): one destination per Program::trace channel, each
  // width x height floats (nullptr: not wanted), and, when not empty, one PlaneTransform per
  // channel applied as its values are stored. infer whitens the trace straight into the
  // network's input this way, without a second pass over it.
  std::vector<float*> trace_destinations;
  std::vector<PlaneTransform> trace_transforms;
};

struct Frame {
  int width = 0, height = 0;           // window size
  std::vector<float> color;            // 3 planes (R,G,B), channel-major, width*height each
  std::vector<std::string> aux_names;  // "normal.x", "normal.y", "depth", ...
  std::vector<float> aux;              // aux planes, same order
  std::vector<float> trace;            // Program::trace.size() planes
  std::vector<float> jitter;           // 2 planes (n1, n2) when requested and spp == 1
  const float* plane(const std::vector<float>& v, size_t i) const {
    return v.data() + i * size_t(width) * height;
  }
};

class Renderer {  // compiled once per (program, scene), reused for many frames/tiles
 public:
  // Throws std::runtime_error (missing texture, bad mesh, unknown per-pixel input).
  Renderer(const Program& program, const SceneSettings& scene);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // spp > 1: streaming mean of colour and aux, no trace. Throws std::invalid_argument on a
  // malformed request (non-positive sizes, trace with spp > 1).
  Frame render(const RenderRequest& request) const;
  // As render(), into `frame`, reusing its buffers: when they already have the request's
  // sizes nothing is allocated or cleared, so a loop rendering tile after tile (training,
  // benchmarks) pays for the trace memory once. Same results as render().
  void render_into(const RenderRequest& request, Frame& frame) const;

  // Per pixel of the request's window (row-major), 1 where the ray through the pixel's
  // centre hits the scene's geometry and 0 where it misses it (the shader then reads 0 in
  // every hit field); empty when the shader reads no hit field. Only the window, image size
  // and camera of the request are used. For scores split by the two kinds of pixel.
  std::vector<float> pixel_hits(const RenderRequest& request) const;

  // Bytes render(request) will allocate for its result planes (for refusing absurd sizes).
  size_t estimated_frame_bytes(const RenderRequest& request) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace st
