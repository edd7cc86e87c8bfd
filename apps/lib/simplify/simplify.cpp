#include "apps/lib/simplify/simplify.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <queue>
#include <set>

#include "apps/lib/image/flip.h"
#include "apps/lib/image/metrics.h"
#include "apps/lib/load_shader.h"
#include "apps/lib/render_request.h"
#include "apps/lib/simplify/cost_model.h"
#include "apps/lib/simplify/surrogate_fit.h"
#include "compiler/dce.h"

namespace st {

std::vector<Edit> SimplifyResult::edits_of(const VariantPoint& point) const {
  std::vector<Edit> edits;
  for (size_t i : point.edits) edits.push_back(candidates[i]);
  return edits;
}

namespace {

std::string format(const char* fmt, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, a, b, c);
  return buf;
}

// Frames of one camera split at the evaluation size, same jitter for every variant.
class FrameSet {
 public:
  FrameSet(const DenoiseScene& scene, const SimplifyOptions& options, const std::string& split, int count, int width)
      : scene_(scene), options_(options), views_(scene.views(split, count, options.seed)) {
    width_ = std::max(8, width);
    height_ = std::max(8, int(std::lround(double(width_) * scene.settings.image_height / scene.settings.image_width)));
  }
  int pixels() const { return width_ * height_; }
  size_t views() const { return views_.size(); }

  RenderRequest request(size_t view, bool trace) const {
    RenderRequest r = view_request(width_, height_, views_[view], options_.threads);
    r.spp = trace ? 1 : options_.spp;
    r.sigma = scene_.settings.input_sigma;
    r.seed = options_.seed;
    r.frame = int(view);
    r.trace = trace;
    r.jitter_channels = false;
    return r;
  }
  // Colour of every view, clamped to [0, 1] (what a display and ꟻLIP see).
  std::vector<std::vector<float>> colour(const Program& program, double* seconds = nullptr, int repeats = 1) const {
    const Renderer renderer(program, scene_.settings.scene);
    std::vector<std::vector<float>> out(views_.size());
    std::vector<double> times;
    for (int rep = 0; rep < std::max(1, repeats); ++rep) {
      const auto start = std::chrono::steady_clock::now();
      for (size_t v = 0; v < views_.size(); ++v) out[v] = renderer.render(request(v, false)).color;
      times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    std::sort(times.begin(), times.end());
    if (seconds) *seconds = times[times.size() / 2];
    for (auto& c : out)
      for (float& x : c) x = std::isfinite(x) ? std::clamp(x, 0.0f, 1.0f) : 0.0f;
    return out;
  }
  // Per view, the trace planes of `nodes` at 1 spp.
  std::vector<std::vector<float>> values(const Program& program, const std::vector<NodeId>& nodes) const {
    Program traced = program;
    traced.trace = nodes;
    const Renderer renderer(traced, scene_.settings.scene);
    std::vector<std::vector<float>> out;
    for (size_t v = 0; v < views_.size(); ++v) out.push_back(renderer.render(request(v, true)).trace);
    return out;
  }
  double mse(const std::vector<std::vector<float>>& reference, const std::vector<std::vector<float>>& test) const {
    double sum = 0;
    for (size_t v = 0; v < reference.size(); ++v)
      sum += mean_squared_error({reference[v], width_, height_}, {test[v], width_, height_});
    return sum / double(reference.size());
  }
  double flip(const std::vector<std::vector<float>>& reference, const std::vector<std::vector<float>>& test) const {
    double sum = 0;
    for (size_t v = 0; v < reference.size(); ++v)
      sum += flip_ldr({reference[v], width_, height_}, {test[v], width_, height_}).mean;
    return sum / double(reference.size());
  }

 private:
  const DenoiseScene& scene_;
  const SimplifyOptions& options_;
  std::vector<CameraSample> views_;
  int width_ = 0, height_ = 0;
};

// Samples of traced values: sample i of plane p is planes[view][p * pixels + pixel].
struct Samples {
  std::vector<NodeId> nodes;
  std::vector<size_t> picks;  // (view * pixels + pixel) of each sample, spread evenly
  std::map<NodeId, size_t> plane;
  std::vector<std::vector<float>> planes;
  int pixels = 0;

  double at(NodeId node, size_t sample) const {
    const size_t view = picks[sample] / size_t(pixels), pixel = picks[sample] % size_t(pixels);
    return planes[view][plane.at(node) * size_t(pixels) + pixel];
  }
  size_t count() const { return picks.size(); }
};

// The float inputs each node depends on, as a bit set over Program::inputs (the first 64).
std::vector<uint64_t> input_dependencies(const Program& p) {
  std::vector<uint64_t> deps(p.graph.size(), 0);
  for (NodeId id = 0; id < p.graph.size(); ++id) {
    const Node& n = p.graph[id];
    if (n.op == Op::Input && n.imm < 64 && p.inputs[n.imm].type == Type::F32) deps[id] = uint64_t(1) << n.imm;
    for (int i = 0; i < n.num_args; ++i) deps[id] |= deps[n.arg(i)];
  }
  return deps;
}

// The nodes worth replacing: the most expensive exclusive subgraphs, skipping a node whose
// subgraph is nearly all of one already chosen above it (they would be the same edit).
std::vector<NodeId> node_candidates(const Program& p, size_t limit) {
  const std::vector<double> dominated = dominated_costs(p);
  const double total = estimated_cost(p);
  std::vector<NodeId> order;
  for (NodeId id = 0; id < p.graph.size(); ++id)
    if (p.graph[id].type == Type::F32 && p.graph[id].op != Op::Const && p.graph[id].op != Op::Input &&
        dominated[id] >= 0.01 * total)
      order.push_back(id);
  std::stable_sort(order.begin(), order.end(), [&](NodeId a, NodeId b) { return dominated[a] > dominated[b]; });
  std::vector<NodeId> chosen;
  for (NodeId id : order) {
    if (chosen.size() >= limit) break;
    bool similar = false;
    for (NodeId c : chosen) similar |= c > id && dominated[id] > 0.8 * dominated[c];
    if (!similar) chosen.push_back(id);
  }
  return chosen;
}

struct Scored {
  double cost = 0, mse = 0;
};

}  // namespace

SimplifyResult simplify(const DenoiseScene& scene, const SimplifyOptions& options) {
  auto log = [&](const std::string& line) {
    if (options.log) options.log(line);
  };
  SimplifyResult result;
  ShaderLoadOptions load;
  load.compile.keep_loop_values = true;
  result.original = load_shader(scene.shader_path, load).program;
  const Program& original = result.original;
  const double original_cost = estimated_cost(original);
  const FrameSet fit_frames(scene, options, "train", options.fit_views, options.width);
  const FrameSet error_frames(scene, options, "validation", options.error_views, options.width);
  // Time is measured on one frame of the settings' size: the small error frames take too
  // little time to tell variants apart from the noise of starting threads.
  const FrameSet timing_frames(scene, options, "validation", 1,
                               options.timing_width > 0 ? options.timing_width : scene.settings.image_width);
  const auto reference = error_frames.colour(apply_edits(original, {}));
  auto measure = [&](const Program& variant, VariantPoint& point) {
    const auto frames = error_frames.colour(variant);
    timing_frames.colour(variant, &point.seconds, options.timing_repeats);
    point.mse = error_frames.mse(reference, frames);
    point.flip = error_frames.flip(reference, frames);
    Program live = variant;
    eliminate_dead_nodes(live);
    point.nodes = live.graph.size();
    point.cost = estimated_cost(live);
    point.cost_fraction = point.cost / original_cost;
  };
  result.budget = options.budget;
  if (options.compared) {
    const double fraction = estimated_cost(*options.compared) / original_cost;
    if (options.use_compared_cost) result.budget = fraction;
    log("simplify: the compared shader costs " + format("%.3f", fraction) + " of the original");
  }

  // Sample what the fits need from the original: the candidate nodes, the loops' cut
  // values and the float inputs, on the fit cameras.
  const std::vector<NodeId> nodes = node_candidates(original, size_t(options.max_node_candidates));
  const std::vector<LoopGroup> groups = loop_groups(original);
  std::set<NodeId> wanted(nodes.begin(), nodes.end());
  for (NodeId id = 0; id < original.graph.size(); ++id)
    if (original.graph[id].op == Op::Input && original.inputs[original.graph[id].imm].type == Type::F32) wanted.insert(id);
  std::vector<std::pair<const LoopGroup*, int>> cuts;
  for (const LoopGroup& g : groups) {
    std::set<int> ks;
    for (double f : {0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875}) ks.insert(std::clamp(int(std::lround(f * g.iterations)), 1, g.iterations - 1));
    if (g.iterations < 2) continue;
    for (int k : ks) {
      cuts.emplace_back(&g, k);
      for (const CarriedCut& c : carried_cuts(original, g, k))
        for (NodeId id : {c.final_value, c.kept_value, c.before})
          if (id != kNoNode && original.graph[id].type == Type::F32 && original.graph[id].op != Op::Const) wanted.insert(id);
    }
  }
  Samples samples;
  samples.nodes.assign(wanted.begin(), wanted.end());
  for (size_t i = 0; i < samples.nodes.size(); ++i) samples.plane[samples.nodes[i]] = i;
  samples.pixels = fit_frames.pixels();
  samples.planes = fit_frames.values(original, samples.nodes);
  const size_t total = fit_frames.views() * size_t(samples.pixels);
  const size_t count = std::min(total, size_t(std::max(16, options.max_fit_samples)));
  for (size_t i = 0; i < count; ++i) samples.picks.push_back(i * total / count);
  auto value = [&](NodeId id, size_t s) {
    return original.graph[id].op == Op::Const ? double(std::bit_cast<float>(original.graph[id].imm)) : samples.at(id, s);
  };

  std::vector<int> candidate_group;  // loop group of each candidate (-1: a node edit)
  std::vector<int> candidate_k;
  for (const auto& [group, k] : cuts) {
    result.candidates.push_back(truncate_loop(original, *group, k));
    const std::vector<CarriedCut> cc = carried_cuts(original, *group, k);
    std::vector<float> scales;
    bool any = false;
    for (const CarriedCut& c : cc) {
      float s = 1;
      if (original.graph[c.final_value].type == Type::F32 && c.before != kNoNode) {
        std::vector<double> b, kept, full;
        for (size_t i = 0; i < samples.count(); ++i) {
          const double vb = value(c.before, i), vk = value(c.kept_value, i), vf = value(c.final_value, i);
          if (std::isfinite(vb) && std::isfinite(vk) && std::isfinite(vf)) b.push_back(vb), kept.push_back(vk), full.push_back(vf);
        }
        if (b.size() >= 16) s = float(fit_extrapolation(b, kept, full));
      }
      any |= s != 1;
      scales.push_back(s);
    }
    for (int twice = 0; twice < (any ? 2 : 1); ++twice) {
      candidate_group.push_back(int(group - groups.data()));
      candidate_k.push_back(k);
    }
    if (any) result.candidates.push_back(truncate_loop(original, *group, k, scales));
  }
  const std::vector<uint64_t> deps = input_dependencies(original);
  for (NodeId id : nodes) {
    const Node& node = original.graph[id];
    const std::string where = "line " + std::to_string(node.loc.line) +
                              (node.name ? " '" + original.graph.name_of(id) + "'" : std::string());
    std::vector<double> y;
    std::vector<size_t> finite;
    for (size_t i = 0; i < samples.count(); ++i)
      if (std::isfinite(value(id, i))) finite.push_back(i);
    if (finite.size() < 32) continue;
    double mean = 0;
    for (size_t i : finite) mean += value(id, i);
    mean /= double(finite.size());
    Edit constant;
    constant.label = "value at " + where + " -> constant " + format("%.6g", mean);
    constant.replacements.push_back({Replacement::Kind::Constant, id, float(mean)});
    result.candidates.push_back(constant);
    candidate_group.push_back(-1);
    candidate_k.push_back(0);

    // Inputs: per-pixel ones first, then uniforms that vary between frames (time), at most
    // four, those that vary at all.
    std::vector<uint32_t> inputs;
    std::vector<NodeId> input_nodes;
    for (int pass = 0; pass < 2; ++pass)
      for (NodeId in = 0; in < original.graph.size() && inputs.size() < 4; ++in) {
        const Node& n = original.graph[in];
        if (n.op != Op::Input || n.imm >= 64 || !(deps[id] >> n.imm & 1)) continue;
        if ((original.inputs[n.imm].kind == InputKind::Uniform) != (pass == 1)) continue;
        if (std::find(inputs.begin(), inputs.end(), n.imm) != inputs.end()) continue;
        double lo = INFINITY, hi = -INFINITY;
        for (size_t i : finite) lo = std::min(lo, value(in, i)), hi = std::max(hi, value(in, i));
        if (!(hi > lo)) continue;
        inputs.push_back(n.imm);
        input_nodes.push_back(in);
      }
    if (inputs.empty()) continue;
    std::vector<double> x;
    for (size_t i : finite) {
      y.push_back(value(id, i));
      for (NodeId in : input_nodes) x.push_back(value(in, i));
    }
    for (int degree : {1, 2}) {
      FitOptions fit;
      fit.degree = degree;
      if (Polynomial::all_terms(inputs.size(), degree).size() * 4 > y.size()) continue;
      FitResult r = fit_polynomial(x, y, inputs, fit);
      Edit surrogate;
      surrogate.label = "value at " + where + " -> degree-" + std::to_string(degree) + " fit in";
      for (uint32_t slot : inputs)
        surrogate.label += " " + original.inputs[slot].name +
                           (original.inputs[slot].name == "iTime" ? "" : "." + std::string(1, "xyzw"[original.inputs[slot].component & 3]));
      Replacement rep;
      rep.kind = Replacement::Kind::Polynomial;
      rep.node = id;
      rep.polynomial = std::move(r.polynomial);
      surrogate.replacements.push_back(std::move(rep));
      result.candidates.push_back(std::move(surrogate));
      candidate_group.push_back(-1);
      candidate_k.push_back(0);
    }
  }
  log("simplify: " + std::to_string(result.candidates.size()) + " candidate edits (" + std::to_string(cuts.size()) +
      " loop cuts, " + std::to_string(nodes.size()) + " values); estimated cost " + format("%.0f", original_cost));

  // The search.
  std::vector<size_t> taken;
  auto score = [&](const std::vector<size_t>& edits) {
    std::vector<Edit> list;
    for (size_t i : edits) list.push_back(result.candidates[i]);
    const Program variant = apply_edits(original, list);
    ++result.evaluations;
    return Scored{estimated_cost(variant), error_frames.mse(reference, error_frames.colour(variant))};
  };
  Scored current{original_cost, 0};
  result.path.push_back(VariantPoint{{}, original_cost, 1, 0});
  // Error added per unit of cost saved; a candidate that saves nothing is dropped. Savings
  // past the budget count for nothing, so that of the edits that reach it the one that adds
  // least error wins, not the one that overshoots most.
  auto ratio = [&](const Scored& s) {
    const double saved = current.cost - s.cost;
    const double needed = current.cost - result.budget * original_cost;
    return saved <= 1e-9 * original_cost ? INFINITY : std::max(0.0, s.mse - current.mse) / std::min(saved, needed);
  };
  using Entry = std::pair<double, size_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> queue;
  for (size_t i = 0; i < result.candidates.size(); ++i) {
    const double r = ratio(score({i}));
    if (std::isfinite(r)) queue.push({r, i});
  }
  std::vector<char> dropped(result.candidates.size(), 0);
  while (current.cost > result.budget * original_cost && !queue.empty()) {
    const auto [stale, i] = queue.top();
    queue.pop();
    if (dropped[i]) continue;
    std::vector<size_t> with = taken;
    with.push_back(i);
    const Scored s = score(with);
    const double r = ratio(s);
    if (!std::isfinite(r)) continue;
    if (!queue.empty() && r > queue.top().first) {
      queue.push({r, i});
      continue;
    }
    current = s;
    // A cut supersedes the cuts of the same loop that keep as many iterations or more: it
    // rewires the same final values, so the earlier cut leaves the list.
    if (candidate_group[i] >= 0) {
      for (size_t j = 0; j < result.candidates.size(); ++j)
        if (candidate_group[j] == candidate_group[i] && candidate_k[j] >= candidate_k[i]) dropped[j] = 1;
      std::erase_if(with, [&](size_t j) { return j != i && candidate_group[j] == candidate_group[i]; });
    }
    taken = with;
    dropped[i] = 1;
    result.path.push_back(VariantPoint{taken, s.cost, s.cost / original_cost, s.mse});
    log("simplify: step " + std::to_string(result.path.size() - 1) + ": " + result.candidates[i].label + format(" (cost %.3f, MSE %.3g)", s.cost / original_cost, s.mse));
  }
  result.within_budget = current.cost <= result.budget * original_cost;

  // Cuts come in eighths, so the one that reached the budget may cut more than the budget
  // needs: give each plain cut back as many iterations as the budget allows (cost alone,
  // which needs no render, finds how many), and keep that where it lowers the error.
  auto cost_of = [&](const std::vector<size_t>& edits, const Edit& extra, size_t replace) {
    std::vector<Edit> list;
    for (size_t j : edits) list.push_back(j == replace ? extra : result.candidates[j]);
    return estimated_cost(apply_edits(original, list));
  };
  for (size_t pos = 0; result.within_budget && pos < taken.size(); ++pos) {
    const size_t i = taken[pos];
    const int g = candidate_group[i];
    if (g < 0 || result.candidates[i].label.find("extrapolated") != std::string::npos) continue;
    const LoopGroup& group = groups[size_t(g)];
    int lo = candidate_k[i], hi = group.iterations - 1;  // lo fits the budget; find the most that does
    while (lo < hi) {
      const int mid = (lo + hi + 1) / 2;
      if (cost_of(taken, truncate_loop(original, group, mid), i) <= result.budget * original_cost) lo = mid;
      else hi = mid - 1;
    }
    if (lo == candidate_k[i]) continue;
    result.candidates.push_back(truncate_loop(original, group, lo));
    candidate_group.push_back(g);
    candidate_k.push_back(lo);
    std::vector<size_t> with = taken;
    with[pos] = result.candidates.size() - 1;
    const Scored s = score(with);
    if (s.mse >= current.mse) continue;
    taken = with;
    current = s;
    result.path.push_back(VariantPoint{taken, s.cost, s.cost / original_cost, s.mse});
    log("simplify: refined: " + result.candidates.back().label + format(" (cost %.3f, MSE %.3g)", s.cost / original_cost, s.mse));
  }
  result.chosen = result.path.size() - 1;

  // Measured time, ꟻLIP and size of every point.
  for (VariantPoint& point : result.path) measure(apply_edits(original, result.edits_of(point)), point);
  if (options.compared) measure(*options.compared, result.compared.emplace());
  return result;
}

}  // namespace st
