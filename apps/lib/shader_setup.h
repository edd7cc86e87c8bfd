// One shader made ready for the denoising task: compiled, trace passes run (target 200),
// its settings loaded, a Renderer built, and a hash of everything that determines its
// images (shader source, settings file, bound textures) for cache keys.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "compiler/ir.h"
#include "runtime/camera.h"
#include "runtime/camera_sampler.h"
#include "runtime/render.h"

namespace st {

struct DenoiseScene {
  std::string shader_path, settings_path;
  Program program;                        // after run_trace_passes
  size_t full_trace_length = 0;           // trace length with strategy "full" (for the RGBx width)
  std::unique_ptr<Renderer> renderer;
  std::string scene_hash;                 // shader + settings + textures
  std::string trace_hash;                 // the trace manifest: which values the trace passes kept
  int image_width = 960, image_height = 640;
  int reference_spp = 1000;
  float reference_sigma = 0.5f, input_sigma = 0.3f;
  std::vector<std::string> rgbx_aux;      // settings "aux"
  std::vector<std::string> aux_names;     // the Frame aux plane names this shader produces

  // Cameras and times of `split` ("train", "validation", "test_similar", "test_closer",
  // "test_farther"), deterministic in the seed.
  std::vector<CameraSample> views(const std::string& split, int count, uint64_t seed) const;

  CameraDistribution cameras;
  SceneSettings scene;
};

// `shader_path`: shaders/X.glsl, settings beside it as shaders/X.json. Throws
// std::runtime_error with the compiler's diagnostics or the settings error.
DenoiseScene load_denoise_scene(const std::string& shader_path, int trace_target = 200);

}  // namespace st
