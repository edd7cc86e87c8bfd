// Per-shader settings: shaders/<name>.json parsed into what the renderer, the dataset
// builder and the gallery need (scene, camera distribution per split, time range, image
// size, reference sample count and jitter, RGBx aux outputs, simplified variant).
//
// Schema (paths are relative to the JSON file's folder; optional keys marked ?):
//   { "shader": "x.glsl", "simplified"?: "x_simplified.glsl",
//     "geometry": {"type": "none"|"plane"|"sphere"|"mesh", "normal"?, "offset"?, "center"?,
//                  "radius"?, "file"? (mesh)},
//     "light_dir"?: [x, y, z], "textures"?: {"iChannel0": "textures/a.png", ...},
//     "camera": {"mode": "plane_random"|"trippy_topdown"|"mandelbulb_box"|"gear"|"oceanic"|
//                        "venice_canal", "fov": "regular"|"small"|"small_separable",
//                "train"|"validation"|"test_similar"|"test_closer"|"test_farther":
//                    {"x"?: [lo, hi], "y"?: [lo, hi], "z"?: [lo, hi], "y_offset"?: [lo, hi]},
//                mode constants?: "min_radius", "look_jitter", "look_at", "look_at_jitter",
//                    "min_abs_x", "min_y", "sun_dir", "path_max"},
//     "time": {"min": a, "max": b}, "image"?: {"width": 960, "height": 640},
//     "reference"?: {"spp": 1000, "sigma": 0.5}, "input_sigma"?: 0.3,
//     "aux": ["normal", "depth", ...], "rgbx_channels": N,
//     "reference_trace_length"?: {"full": L, "simplified": L},
//     "trace"?: {"every_nth"?: n, "strategy"?: "stratified:K"|"full"|...} }
// "trace" is how the paper's released implementation subsampled this shader's trace for its
// released models; presets that follow it use these values.
// Every split must be present and carry the ranges its mode reads; unknown keys are errors.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "runtime/camera_sampler.h"
#include "runtime/render.h"

namespace st {

struct ShaderSettings {
  std::string json_path;        // the file the settings came from
  std::string name;             // its stem: "mandelbrot"
  std::string shader_path;      // resolved path of the shader
  std::string simplified_path;  // resolved path of the simplified variant, "" if none
  SceneSettings scene;          // geometry, light, textures (resolved paths)
  CameraDistribution camera;    // includes the time range (camera.time) and image size
  int image_width = 960, image_height = 640;
  int reference_spp = 1000;
  float reference_sigma = 0.5f;  // jitter of reference renders (docs/REPRODUCTION.md §10)
  float input_sigma = 0.3f;      // jitter of the network's 1-spp inputs
  std::vector<std::string> aux;  // names of the RGBx aux outputs, as the shader declares them
  int rgbx_channels = 0;         // RGB + aux components (the reference's RGBx width M)
  int reference_trace_length = 0;             // compiler log length L (docs/REPRODUCTION.md §8), 0 if unknown
  int reference_trace_length_simplified = 0;  // same for the simplified variant
  int trace_every_nth = 1;                    // keep every n-th trace candidate first
  std::string trace_strategy = "full";        // the released subsampling of the trace
};

// Throws std::runtime_error "<file>: <key>: <what was expected>" on a missing file,
// malformed JSON, a missing or mistyped key, an unknown key or value, or a missing split.
ShaderSettings load_shader_settings(const std::string& json_path);
// The same from text already read; `json_path` names the file in errors and anchors
// relative paths.
ShaderSettings parse_shader_settings(std::string_view json_text, const std::string& json_path);

// shaders/x.glsl or shaders/x_simplified.glsl -> shaders/x.json.
std::string settings_path_for_shader(const std::string& shader_path);

}  // namespace st
