#include "apps/lib/learn/denoise_model.h"

#include <stdexcept>
#include <vector>

#include <nlohmann/json.hpp>

#include "apps/lib/hashing.h"
#include "apps/lib/learn/task.h"
#include "apps/lib/learn/temporal.h"

namespace st {

ModelShape model_shape(const DenoiseScene& scene, const DenoiseConfig& config) {
  ModelShape shape;
  shape.layout = make_feature_layout(scene.program, config.features, scene.aux_names, scene.settings.aux,
                                     config.ours_includes_rgbx);
  shape.net.colour_inputs = shape.layout.colour_inputs;
  shape.net.padding = Padding::Valid;
  shape.net.seed = config.seed;
  if (config.features == FeatureSet::Trace) {
    shape.net.first_width = 48;
  } else {
    // Ours at the full trace length: every trace channel plus the two jitter channels.
    const int n_full = int(scene.full_trace_length) + 2;
    shape.net.first_width = width_for_baseline(n_full, shape.layout.size());
  }
  // A task's condition planes follow the shader's aux planes in every input frame (task.h);
  // the baseline's width is that of its own features, as the paper's.
  const Task& task = task_named(config.task);
  for (size_t k = 0; k < task.conditions.size(); ++k) {
    shape.layout.condition_inputs.push_back(shape.layout.size());
    shape.layout.channels.push_back({FeatureSource::Kind::Aux, int(scene.aux_names.size() + k)});
    shape.layout.names.push_back("condition." + task.conditions[k]);
  }
  shape.net.input_channels = shape.layout.size();
  if (config.temporal_frames > 0) {
    shape.net.late_channels = kTemporalLateChannels;
    shape.net.late_layers_xavier = config.temporal_init == "xavier";
  }
  return shape;
}

std::string whitening_tag(const DenoiseScene& scene, const FeatureLayout& layout) {
  Fnv1a names;
  for (const std::string& n : layout.names) names.add(n).add(",");
  return "scene " + scene.scene_hash + " trace " + scene.trace_hash + " features " + feature_set_name(layout.set) + " channels " +
         std::to_string(layout.size()) + " names " + names.hex();
}

CheckpointMetadata checkpoint_identity(const DenoiseScene& scene, FeatureSet features) {
  return {{"features", feature_set_name(features)}, {"scene_hash", scene.scene_hash}, {"trace_hash", scene.trace_hash}};
}

void require_own_checkpoint(const std::string& path, const DenoiseScene& scene, FeatureSet features) {
  const CheckpointMetadata stored = read_checkpoint_info(path).metadata;
  for (const auto& [key, expected] : checkpoint_identity(scene, features)) {
    const auto it = stored.find(key);
    if (it != stored.end() && it->second != expected)
      throw std::runtime_error(path + ": a checkpoint of another model (" + key + " " + it->second + ", this model's " +
                               expected + "); was it copied from another model directory?");
  }
}

WhiteningOptions denoise_whitening_options(const DenoiseConfig& config) {
  WhiteningOptions o = released_whitening_options();
  o.released_edge_cases = config.released_whitening_edge_cases;
  return o;
}

void fix_colour_channels(WhiteningStats& stats, const FeatureLayout& layout) {
  for (int c : layout.colour_inputs) {
    ChannelWhitening& w = stats.channels.at(size_t(c));
    w.lo = 0;
    w.hi = 1;
    w.scale = 2;
    w.bias = -1;
    w.nan_value = 0;
    w.discrete = false;
  }
  for (int c : layout.condition_inputs) {
    ChannelWhitening& w = stats.channels.at(size_t(c));
    w = ChannelWhitening{};
    w.lo = 0, w.hi = 1, w.nan_value = 0;
  }
}

nlohmann::json trace_record(const DenoiseScene& scene, const DenoiseConfig& config) {
  return {{"strategy", scene.trace_strategy},
          {"target", config.trace_target},
          {"order", scene.trace_order},
          {"every_nth", scene.trace_every_nth},
          {"emulate_branches", scene.emulate_branches},
          {"keeps_outputs", scene.ours_includes_rgbx},
          {"channels", scene.program.trace.size()},
          {"subsample_input_channels", scene.full_trace_length}};
}

void require_same_trace(const nlohmann::json& stored, const DenoiseScene& scene, const DenoiseConfig& config,
                        const std::string& config_path, const std::string& advice) {
  if (stored.contains("trace") && stored["trace"].is_object()) {
    const nlohmann::json now = trace_record(scene, config);
    for (const auto& [key, value] : now.items()) {
      const auto it = stored["trace"].find(key);
      if (it != stored["trace"].end() && *it != value)
        throw std::runtime_error(config_path + ": the model was trained on a trace with " + key + " " + it->dump() +
                                 ", the compiler now gives " + value.dump() + " for " + scene.shader_path + "; " +
                                 advice);
    }
  }
  if (stored.contains("trace_hash") && stored["trace_hash"] != scene.trace_hash)
    throw std::runtime_error(config_path + ": the trace passes now select other channels of " + scene.shader_path +
                             " than the model was trained on (trace hash " + stored["trace_hash"].dump() + ", now \"" +
                             scene.trace_hash + "\"); " + advice);
}

void fill_whitened(const Frame& frame, const FeatureLayout& layout, const WhiteningStats& stats, Tensor& input,
                   int b, bool trace_already_there) {
  if (input.c() != layout.size() || input.h() != frame.height || input.w() != frame.width || b < 0 || b >= input.n())
    throw std::invalid_argument("fill_whitened: input tensor " + input.shape_string() + " does not fit a " +
                                std::to_string(layout.size()) + "-channel " + std::to_string(frame.width) + "x" +
                                std::to_string(frame.height) + " frame");
  std::vector<float*> planes(size_t(layout.size()));
  for (int c = 0; c < layout.size(); ++c)
    if (!trace_already_there || layout.channels[size_t(c)].kind != FeatureSource::Kind::Trace)
      planes[size_t(c)] = input.plane(b, c);
  whiten_planes_into(stats, feature_planes(frame, layout, trace_already_there), planes, input.plane_size());
}

void whiten_trace_as_stored(RenderRequest& request, size_t trace_channels, const FeatureLayout& layout,
                            const WhiteningStats& stats, Tensor& input, int b) {
  if (input.c() != layout.size() || input.h() != request.height || input.w() != request.width || b < 0 ||
      b >= input.n())
    throw std::invalid_argument("whiten_trace_as_stored: input tensor " + input.shape_string() + " does not fit the " +
                                std::to_string(request.width) + "x" + std::to_string(request.height) + " request");
  request.trace_destinations.assign(trace_channels, nullptr);
  request.trace_transforms.assign(trace_channels, PlaneTransform{});
  for (int c = 0; c < layout.size(); ++c) {
    const FeatureSource& s = layout.channels[size_t(c)];
    if (s.kind != FeatureSource::Kind::Trace) continue;
    if (request.trace_destinations.at(size_t(s.index)))  // make_feature_layout lists each channel once
      throw std::logic_error("trace channel " + std::to_string(s.index) + " is twice in the input layout");
    request.trace_destinations[size_t(s.index)] = input.plane(b, c);
    request.trace_transforms[size_t(s.index)] = whitening_transform(stats, size_t(c));
  }
}

}  // namespace st
