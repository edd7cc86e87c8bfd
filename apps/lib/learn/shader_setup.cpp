#include "apps/lib/learn/shader_setup.h"

#include <filesystem>
#include <stdexcept>

#include "apps/lib/hashing.h"
#include "apps/lib/learn/task.h"
#include "apps/lib/load_shader.h"
#include "apps/lib/shader_settings.h"
#include "apps/lib/trace_sampler.h"
#include "compiler/passes/pipeline.h"
#include "compiler/trace_manifest.h"

namespace st {

std::vector<CameraSample> DenoiseScene::views(const std::string& split, int count, uint64_t seed) const {
  return sample_cameras(settings.camera, split, count, seed);
}

RenderRequest DenoiseScene::request(const CameraSample& view, int threads, const ImageWindow& window) const {
  return view_request(settings.image_width, settings.image_height, view, threads, window);
}

namespace {

// Everything that determines a shader's images: its source, its settings, its textures.
std::string scene_hash_of(const std::string& shader_path, const ShaderSettings& settings) {
  Fnv1a hash;
  hash.add_file(shader_path).add("|").add_file(settings.json_path);
  for (const std::string& texture : settings.scene.textures)
    if (!texture.empty()) hash.add("|").add_file(texture);
  return hash.hex();
}

}  // namespace

DenoiseScene load_denoise_scene(const std::string& shader_path, const TraceChoice& trace) {
  DenoiseScene s;
  s.shader_path = shader_path;
  s.settings = load_shader_settings(settings_path_for_shader(shader_path));
  const ShaderSettings& settings = s.settings;
  Program compiled = load_shader(shader_path).program;

  // The settings' trace block describes the full shader, not its simplified variant.
  const bool settings_trace = trace.strategy == "shader";
  const bool is_main_shader = std::filesystem::equivalent(settings.shader_path, shader_path);
  s.trace_strategy = settings_trace ? (is_main_shader ? settings.trace_strategy : "full") : trace.strategy;
  s.trace_every_nth = settings_trace && is_main_shader ? settings.trace_every_nth : 1;
  TracePipelineOptions options;
  options.target = trace.target;
  options.trace_order = trace.order;
  options.every_nth = s.trace_every_nth;
  options.keep_outputs = trace.ours_includes_rgbx;
  options.sample_trace = rendered_trace_sampler(settings);
  options.emulate_branches = trace.emulate_branches;
  s.ours_includes_rgbx = trace.ours_includes_rgbx;
  s.emulate_branches = trace.emulate_branches;
  s.trace_order = trace.order;
  Program full = compiled;
  TracePipelineOptions full_options = options;
  full_options.strategy = "full";
  run_trace_passes(full, full_options);
  s.full_trace_length = full.trace.size();

  s.program = std::move(compiled);
  options.strategy = s.trace_strategy;
  const std::vector<PassReport> reports = run_trace_passes(s.program, options);
  s.subsample_input = subsample_input(reports);
  s.subsample_positions = subsample_input_positions(reports);

  // Emulation changes the channels' values, not always their manifest lines (a wrapped
  // select reads like any select), so it enters the hash apart; without it the hash is the
  // manifest's alone, as models trained before the option was recorded have it.
  s.trace_hash = Fnv1a()
                     .add(format_manifest(trace_manifest(s.program)))
                     .add(trace.emulate_branches ? "|emulate_branches" : "")
                     .hex();
  s.renderer = std::make_unique<Renderer>(s.program, settings.scene);

  s.scene_hash = scene_hash_of(shader_path, settings);
  s.target_hash = s.scene_hash;

  // The aux plane names as the renderer produces them, from a one-pixel render.
  RenderRequest probe;
  probe.image_width = settings.image_width;
  probe.image_height = settings.image_height;
  probe.width = probe.height = 1;
  probe.trace = false;
  probe.jitter_channels = false;
  s.aux_names = s.renderer->render(probe).aux_names;
  return s;
}

DenoiseScene load_task_scene(const std::string& shader_path, const std::string& task, const TraceChoice& trace) {
  if (!task_named(task).input_from_simplified) return load_denoise_scene(shader_path, trace);
  const ShaderSettings settings = load_shader_settings(settings_path_for_shader(shader_path));
  if (settings.simplified_path.empty())
    throw std::runtime_error(settings.json_path + " names no simplified variant (\"simplified\"), which task " + task +
                             " learns from");
  DenoiseScene s = load_denoise_scene(settings.simplified_path, trace);
  Program full = load_shader(shader_path).program;
  full.trace.clear();  // references carry no trace
  s.target_renderer = std::make_unique<Renderer>(full, settings.scene);
  s.target_hash = scene_hash_of(shader_path, settings);
  return s;
}

}  // namespace st
