// One shader made ready for the denoising task: compiled, trace passes run (as TraceChoice says),
// its settings loaded, a Renderer built, and a hash of everything that determines its
// images (shader source, settings file, bound textures) for cache keys.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "apps/lib/render_request.h"
#include "apps/lib/shader_settings.h"
#include "compiler/ir.h"
#include "compiler/passes/pipeline.h"
#include "runtime/camera.h"
#include "runtime/camera_sampler.h"
#include "runtime/render.h"

namespace st {

// How the trace is selected. Strategy "shader" takes the shader settings' "trace" block (the
// reference implementation's per-shader subsampling, every_nth included); any other value
// is a strategy of compiler/passes/subsample.h with every_nth 1.
struct TraceChoice {
  std::string strategy = "uniform";
  int target = kDefaultTraceLength;
  std::string order = "program";  // program | depth_first
  bool ours_includes_rgbx = true;  // subsampling keeps colour and aux; false only for the ablation
  bool emulate_branches = false;   // paper Appendix G: 0 in the channels of branches not taken
};

struct DenoiseScene {
  ShaderSettings settings;                // the settings file beside the shader, whole
  std::string shader_path;                // the shader compiled: the settings' or its simplified variant
  Program program;                        // after run_trace_passes
  size_t full_trace_length = 0;           // trace length with strategy "full" after every_nth (the RGBx width)
  std::string trace_strategy;             // the strategy that ran (after resolving "shader")
  int trace_every_nth = 1;
  std::string trace_order = "program";    // TraceChoice's
  bool ours_includes_rgbx = true;         // TraceChoice's
  bool emulate_branches = false;          // TraceChoice's
  // The trace the subsample pass received (full_trace_length channels): the list importance
  // files index (compiler/passes/subsample.h). And, for each channel of program.trace, its
  // position in that list (-1 for a channel the strategy made: mean_var summaries).
  std::vector<NodeId> subsample_input;
  std::vector<long> subsample_positions;
  std::unique_ptr<Renderer> renderer;
  std::string scene_hash;                 // shader + settings + textures
  std::string trace_hash;                 // the trace manifest (which values the trace passes kept) and emulation
  std::vector<std::string> aux_names;     // the Frame aux plane names this shader produces
  // What the references show, when it is not this shader (task "simplified": the full
  // shader, whose look a model learns to give the simplified one's trace); null: renderer.
  std::unique_ptr<Renderer> target_renderer;
  std::string target_hash;                // scene hash of what the references render (cache keys)
  const Renderer& reference_renderer() const { return target_renderer ? *target_renderer : *renderer; }

  // Cameras and times of `split` ("train", "validation", "test_similar", "test_closer",
  // "test_farther"), deterministic in the seed.
  std::vector<CameraSample> views(const std::string& split, int count, uint64_t seed) const;
  // The request for `window` (the whole image by default) of the settings' image from `view`.
  RenderRequest request(const CameraSample& view, int threads, const ImageWindow& window = {}) const;
};

// `shader_path`: shaders/X.glsl, settings beside it as shaders/X.json. Throws
// std::runtime_error with the compiler's diagnostics or the settings error.
DenoiseScene load_denoise_scene(const std::string& shader_path, const TraceChoice& trace = {});

// The scene of a task (train --task, task.h): load_denoise_scene, or for a task whose input is
// the simplified shader's (paper §5.2) its input, trace and aux features from the settings'
// simplified variant and its references from the full shader. Throws std::runtime_error for
// an unknown task or a settings file that names no simplified variant.
DenoiseScene load_task_scene(const std::string& shader_path, const std::string& task, const TraceChoice& trace = {});

}  // namespace st
