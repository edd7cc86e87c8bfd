#include "apps/lib/learn/features.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace st {

FeatureSet parse_feature_set(const std::string& name) {
  if (name == "trace") return FeatureSet::Trace;
  if (name == "rgbx") return FeatureSet::Rgbx;
  if (name == "rgb") return FeatureSet::Rgb;
  throw std::invalid_argument("unknown feature set '" + name + "' (expected trace, rgbx or rgb)");
}

const char* feature_set_name(FeatureSet set) {
  switch (set) {
    case FeatureSet::Trace: return "trace";
    case FeatureSet::Rgbx: return "rgbx";
    case FeatureSet::Rgb: return "rgb";
  }
  return "?";
}

namespace {

// The aux planes of `frame_aux_names` that the settings' RGBx list selects, in plane order.
// Throws when a listed feature is not an output of the shader.
std::vector<int> selected_aux_planes(const std::vector<std::string>& frame_aux_names,
                                     const std::vector<std::string>& selected_aux) {
  auto base = [](const std::string& n) { return n.substr(0, n.find('.')); };
  for (const std::string& wanted : selected_aux)
    if (std::none_of(frame_aux_names.begin(), frame_aux_names.end(),
                     [&](const std::string& n) { return base(n) == wanted; }))
      throw std::runtime_error("RGBx feature '" + wanted + "' is not an output of the shader");
  std::vector<int> planes;
  for (size_t i = 0; i < frame_aux_names.size(); ++i)
    if (selected_aux.empty() ||
        std::find(selected_aux.begin(), selected_aux.end(), base(frame_aux_names[i])) != selected_aux.end())
      planes.push_back(int(i));
  return planes;
}

// The graph node behind each aux plane: the components of outputs[1..] in order (the
// renderer's plane order).
std::vector<NodeId> aux_plane_nodes(const Program& program) {
  std::vector<NodeId> nodes;
  for (size_t o = 1; o < program.outputs.size(); ++o)
    nodes.insert(nodes.end(), program.outputs[o].components.begin(), program.outputs[o].components.end());
  return nodes;
}

}  // namespace

FeatureLayout make_feature_layout(const Program& program, FeatureSet set,
                                  const std::vector<std::string>& frame_aux_names,
                                  const std::vector<std::string>& selected_aux, bool ours_includes_rgbx) {
  FeatureLayout layout;
  layout.set = set;
  static const char* kColourNames[3] = {"R", "G", "B"};
  auto add = [&](FeatureSource::Kind kind, int index, std::string name) {
    layout.channels.push_back({kind, index});
    layout.names.push_back(std::move(name));
  };
  const std::vector<int> aux_planes =
      set == FeatureSet::Rgb ? std::vector<int>{} : selected_aux_planes(frame_aux_names, selected_aux);
  if (set == FeatureSet::Trace) {
    auto in_trace = [&](NodeId id) { return std::find(program.trace.begin(), program.trace.end(), id) - program.trace.begin(); };
    for (size_t i = 0; i < program.trace.size(); ++i) add(FeatureSource::Kind::Trace, int(i), "trace." + std::to_string(i));
    add(FeatureSource::Kind::Jitter, 0, "jitter.n1");
    add(FeatureSource::Kind::Jitter, 1, "jitter.n2");
    layout.colour_inputs.assign(3, -1);
    if (!program.outputs.empty())
      for (int c = 0; c < 3 && c < int(program.outputs[0].components.size()); ++c) {
        const ptrdiff_t at = in_trace(program.outputs[0].components[c]);
        if (at < ptrdiff_t(program.trace.size())) layout.colour_inputs[c] = int(at);
      }
    for (int c = 0; c < 3; ++c)
      if (layout.colour_inputs[c] < 0) {
        layout.colour_inputs[c] = layout.size();
        add(FeatureSource::Kind::Colour, c, kColourNames[c]);
      }
    // Ours sees everything RGBx sees: an aux feature the trace does not hold is appended.
    const std::vector<NodeId> nodes = aux_plane_nodes(program);
    for (int plane : ours_includes_rgbx ? aux_planes : std::vector<int>{})
      if (size_t(plane) >= nodes.size() || in_trace(nodes[size_t(plane)]) == ptrdiff_t(program.trace.size()))
        add(FeatureSource::Kind::Aux, plane, "aux." + frame_aux_names[size_t(plane)]);
    return layout;
  }
  for (int c = 0; c < 3; ++c) {
    layout.colour_inputs.push_back(c);
    add(FeatureSource::Kind::Colour, c, kColourNames[c]);
  }
  for (int plane : aux_planes) add(FeatureSource::Kind::Aux, plane, "aux." + frame_aux_names[size_t(plane)]);
  return layout;
}

std::vector<const float*> feature_planes(const Frame& frame, const FeatureLayout& layout, bool skip_trace) {
  const size_t plane = size_t(frame.width) * frame.height;
  std::vector<const float*> planes(size_t(layout.size()));
  for (int c = 0; c < layout.size(); ++c) {
    const FeatureSource& s = layout.channels[size_t(c)];
    if (skip_trace && s.kind == FeatureSource::Kind::Trace) continue;
    const std::vector<float>* source = nullptr;
    switch (s.kind) {
      case FeatureSource::Kind::Trace: source = &frame.trace; break;
      case FeatureSource::Kind::Jitter: source = &frame.jitter; break;
      case FeatureSource::Kind::Colour: source = &frame.color; break;
      case FeatureSource::Kind::Aux: source = &frame.aux; break;
    }
    if (source->size() < (size_t(s.index) + 1) * plane)
      throw std::invalid_argument("the frame lacks input channel " + layout.names[size_t(c)]);
    planes[size_t(c)] = source->data() + size_t(s.index) * plane;
  }
  return planes;
}

void gather_features(const Frame& frame, const FeatureLayout& layout, Tensor& input, int batch_index) {
  if (input.c() != layout.size() || input.h() != frame.height || input.w() != frame.width ||
      batch_index < 0 || batch_index >= input.n())
    throw std::invalid_argument("gather_features: input tensor " + input.shape_string() + " does not fit a " +
                                std::to_string(layout.size()) + "-channel " + std::to_string(frame.width) + "x" +
                                std::to_string(frame.height) + " frame");
  const std::vector<const float*> planes = feature_planes(frame, layout);
  const size_t plane = size_t(frame.width) * frame.height;
  for (int c = 0; c < layout.size(); ++c)
    std::memcpy(input.plane(batch_index, c), planes[size_t(c)], plane * sizeof(float));
}

}  // namespace st
