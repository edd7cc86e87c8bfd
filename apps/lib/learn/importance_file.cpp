#include "apps/lib/learn/importance_file.h"

#include <algorithm>
#include <cstdio>
#include <numeric>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>

#include "compiler/trace_manifest.h"

namespace st {

std::string ScoredChannel::description() const {
  if (source.empty()) return variable;
  std::string text = source;
  text += ' ';
  if (variable.empty()) text.append("(").append(op).append(")");
  else text += variable;
  if (iteration >= 0) text.append(" it ").append(std::to_string(iteration));
  return text;
}

std::string ScoredChannel::label() const {
  // Directories say nothing a reader of the chart needs; the file name and line do.
  const size_t slash = source.find_last_of('/');
  return slash == std::string::npos ? description() : description().substr(slash + 1);
}

std::vector<ScoredChannel> scored_channels(const DenoiseScene& scene, const FeatureLayout& layout,
                                           const std::vector<double>& theta) {
  if (theta.size() != size_t(layout.size()))
    throw std::invalid_argument("scored_channels: " + std::to_string(theta.size()) + " scores for " +
                                std::to_string(layout.size()) + " input channels");
  const std::vector<TraceChannel> manifest = trace_manifest(scene.program);
  std::unordered_map<NodeId, long> position;
  for (size_t i = 0; i < scene.subsample_input.size(); ++i) position.emplace(scene.subsample_input[i], long(i));
  // Colour and aux inputs appended to the trace are output components; where one is a
  // channel of the subsample input (a strategy dropped it), it has an index there too.
  auto output_node = [&](const FeatureSource& s) -> NodeId {
    if (s.kind == FeatureSource::Kind::Colour && !scene.program.outputs.empty() &&
        size_t(s.index) < scene.program.outputs[0].components.size())
      return scene.program.outputs[0].components[size_t(s.index)];
    if (s.kind == FeatureSource::Kind::Aux) {
      int plane = s.index;
      for (size_t o = 1; o < scene.program.outputs.size(); ++o) {
        const auto& components = scene.program.outputs[o].components;
        if (plane < int(components.size())) return components[size_t(plane)];
        plane -= int(components.size());
      }
    }
    return kNoNode;
  };
  // An index belongs to one input: an output component appended although its channel is in
  // the trace (emulation wraps it in a select that the layout does not recognise) keeps none.
  std::unordered_set<long> taken;
  for (const FeatureSource& s : layout.channels)
    if (s.kind == FeatureSource::Kind::Trace && size_t(s.index) < scene.subsample_positions.size())
      taken.insert(scene.subsample_positions[size_t(s.index)]);
  std::vector<ScoredChannel> out;
  for (int c = 0; c < layout.size(); ++c) {
    const FeatureSource& s = layout.channels[size_t(c)];
    ScoredChannel sc;
    sc.input = c;
    sc.score = theta[size_t(c)];
    sc.variable = layout.names[size_t(c)];
    if (s.kind == FeatureSource::Kind::Trace && size_t(s.index) < manifest.size()) {
      const TraceChannel& m = manifest[size_t(s.index)];
      sc.source = m.source;
      sc.variable = m.variable;
      sc.op = m.op;
      sc.iteration = m.loop >= 0 ? m.iteration : -1;
      if (size_t(s.index) < scene.subsample_positions.size()) sc.trace_index = scene.subsample_positions[size_t(s.index)];
    } else if (const NodeId node = output_node(s); node != kNoNode) {
      if (const auto it = position.find(node); it != position.end() && !taken.count(it->second)) sc.trace_index = it->second;
    }
    out.push_back(std::move(sc));
  }
  std::stable_sort(out.begin(), out.end(), [](const ScoredChannel& a, const ScoredChannel& b) { return a.score > b.score; });
  return out;
}

std::string format_importance_file(const DenoiseScene& scene, const std::vector<ScoredChannel>& channels,
                                   const std::vector<std::string>& about) {
  auto score_text = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return std::string(buf);
  };
  std::string text = "# shadetrace channel importance (paper section 6.1): theta = |mean over pixels of dL/dz * z| on\n"
                     "# the whitened input z, L the L2 colour loss, averaged over the images.\n";
  for (const std::string& line : about) text += "# " + line + "\n";
  size_t listed = 0;
  for (const ScoredChannel& c : channels) listed += c.trace_index >= 0;
  text += "# index: the channel's position in the trace as the subsample pass receives it (" +
          std::to_string(scene.subsample_input.size()) + " channels: trace order " + scene.trace_order +
          ", every_nth " + std::to_string(scene.trace_every_nth) + "), what\n"
          "# `--trace ranked:FILE` and `ranked_low:FILE` choose from; " +
          std::to_string(listed) + " of them are listed (those the model saw), highest score first.\n"
          "# index score  # source variable iteration\n";
  for (const ScoredChannel& c : channels)
    if (c.trace_index >= 0)
      text += std::to_string(c.trace_index) + " " + score_text(c.score) + "  # " + c.description() + "\n";
  bool header = false;
  for (const ScoredChannel& c : channels)
    if (c.trace_index < 0) {
      if (!header) text += "# network inputs that are not channels of that trace (no index):\n";
      header = true;
      text += "#   " + c.label() + " " + score_text(c.score) + "\n";
    }
  return text;
}

PlotImage plot_importance(const std::vector<ScoredChannel>& channels, int top, const std::string& title) {
  std::vector<Bar> bars;
  for (size_t i = 0; i < channels.size() && int(i) < top; ++i) {
    const ScoredChannel& c = channels[i];
    std::string label;
    if (c.trace_index >= 0) label.append("[").append(std::to_string(c.trace_index)).append("] ");
    bars.push_back({label + c.label(), c.score});
  }
  return plot_bars(bars, title);
}

}  // namespace st
