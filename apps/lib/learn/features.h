// The network inputs of each feature set (paper §5, docs/REPRODUCTION.md §6):
//   trace: every trace plane of the (subsampled) Program::trace, then the two jitter values
//          (n1, n2) of the pixel, then any output colour component and any RGBx aux feature
//          not already in the trace (so ours ⊇ RGBx, as the reference implementation);
//   rgbx:  colour (R, G, B) plus the shader's hand-picked auxiliary outputs;
//   rgb:   colour only.
// A layout is a pure function of the program and the aux names; it tells which Frame planes
// become which input channel, and which input channels are the 1-spp colour (the feature-
// reduction layer's identity initialisation passes those through).
#pragma once

#include <string>
#include <vector>

#include "compiler/ir.h"
#include "nn/tensor.h"
#include "runtime/render.h"

namespace st {

enum class FeatureSet { Trace, Rgbx, Rgb };
// "trace" | "rgbx" | "rgb"; throws std::invalid_argument naming the accepted values.
FeatureSet parse_feature_set(const std::string& name);
const char* feature_set_name(FeatureSet set);

struct FeatureSource {
  enum class Kind { Trace, Jitter, Colour, Aux } kind;
  int index;  // plane index within that Frame vector
};

struct FeatureLayout {
  FeatureSet set = FeatureSet::Trace;
  std::vector<FeatureSource> channels;  // input channel i comes from channels[i]
  std::vector<std::string> names;       // "trace.17", "jitter.n1", "R", "aux.depth", ...
  std::vector<int> colour_inputs;       // input channels holding R, G, B
  std::vector<int> condition_inputs;    // input channels a task adds (task.h), not whitened
  int size() const { return int(channels.size()); }
};

// `selected_aux`: the settings' RGBx list ("normal", "depth", ...); an aux plane is used when
// its name before the first '.' is listed (an empty list takes every aux output). Throws
// std::runtime_error when a listed aux output is not among `frame_aux_names`.
FeatureLayout make_feature_layout(const Program& program, FeatureSet set,
                                  const std::vector<std::string>& frame_aux_names,
                                  const std::vector<std::string>& selected_aux, bool ours_includes_rgbx = true);

// The frame plane behind each input channel (nullptr for trace channels when
// `skip_trace`). Throws std::invalid_argument when the frame lacks one.
std::vector<const float*> feature_planes(const Frame& frame, const FeatureLayout& layout, bool skip_trace = false);

// Copies frame planes into image `batch_index` of `input` (shape (B, layout.size(), H, W),
// H x W = the frame's window). NaN and infinities are kept (whitening maps them).
void gather_features(const Frame& frame, const FeatureLayout& layout, Tensor& input, int batch_index);

}  // namespace st
