#include "apps/lib/simplify/simplify.h"

#include <algorithm>
#include <bit>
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
  // `seconds`: the time of rendering them, the renderer's set-up not included.
  std::vector<std::vector<float>> colour(const Program& program, double* seconds = nullptr) const {
    const Renderer renderer(program, scene_.settings.scene);
    std::vector<std::vector<float>> out(views_.size());
    const auto start = std::chrono::steady_clock::now();
    for (size_t v = 0; v < views_.size(); ++v) out[v] = renderer.render(request(v, false)).color;
    if (seconds) *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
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

// The candidate edits (SimplifyResult::candidates) with, for each, the loop group it cuts
// (-1: a value edit) and how many iterations that cut keeps.
struct Candidates {
  std::vector<Edit>& edits;
  std::vector<int> group, kept;

  void add(Edit e, int g = -1, int k = 0) {
    edits.push_back(std::move(e));
    group.push_back(g);
    kept.push_back(k);
  }
};

// Every loop group cut to 1/8, 2/8, ... 7/8 of its iterations: (group index, iterations kept).
std::vector<std::pair<size_t, int>> cut_points(const std::vector<LoopGroup>& groups) {
  std::vector<std::pair<size_t, int>> cuts;
  for (size_t g = 0; g < groups.size(); ++g) {
    if (groups[g].iterations < 2) continue;
    std::set<int> ks;
    for (int eighth = 1; eighth < 8; ++eighth)
      ks.insert(std::clamp(int(std::lround(eighth * groups[g].iterations / 8.0)), 1, groups[g].iterations - 1));
    for (int k : ks) cuts.emplace_back(g, k);
  }
  return cuts;
}

// The values the fits need, from the original on the fit cameras: the candidate nodes, the
// values each cut reads and rewires, and the float inputs.
Samples sample_original(const Program& original, const FrameSet& frames, const std::vector<NodeId>& nodes,
                        const std::vector<LoopGroup>& groups, const std::vector<std::pair<size_t, int>>& cuts,
                        int max_samples) {
  std::set<NodeId> wanted(nodes.begin(), nodes.end());
  for (NodeId id = 0; id < original.graph.size(); ++id)
    if (original.graph[id].op == Op::Input && original.inputs[original.graph[id].imm].type == Type::F32) wanted.insert(id);
  for (const auto& [g, k] : cuts)
    for (const CarriedCut& c : carried_cuts(original, groups[g], k))
      for (NodeId id : {c.final_value, c.kept_value, c.before})
        if (id != kNoNode && original.graph[id].type == Type::F32 && original.graph[id].op != Op::Const) wanted.insert(id);
  Samples samples;
  samples.nodes.assign(wanted.begin(), wanted.end());
  for (size_t i = 0; i < samples.nodes.size(); ++i) samples.plane[samples.nodes[i]] = i;
  samples.pixels = frames.pixels();
  samples.planes = frames.values(original, samples.nodes);
  const size_t total = frames.views() * size_t(samples.pixels);
  const size_t count = std::min(total, size_t(std::max(16, max_samples)));
  for (size_t i = 0; i < count; ++i) samples.picks.push_back(i * total / count);
  return samples;
}

double sample_value(const Program& p, const Samples& samples, NodeId id, size_t s) {
  return p.graph[id].op == Op::Const ? double(std::bit_cast<float>(p.graph[id].imm)) : samples.at(id, s);
}

// Each cut plainly, and with a fitted extrapolation of every float value it rewires where
// one differs from no correction.
void add_loop_cuts(const Program& original, const std::vector<LoopGroup>& groups,
                   const std::vector<std::pair<size_t, int>>& cuts, const Samples& samples, Candidates& out) {
  for (const auto& [g, k] : cuts) {
    out.add(truncate_loop(original, groups[g], k), int(g), k);
    std::vector<float> scales;
    bool any = false;
    for (const CarriedCut& c : carried_cuts(original, groups[g], k)) {
      float scale = 1;
      if (original.graph[c.final_value].type == Type::F32 && c.before != kNoNode) {
        std::vector<double> before, kept, full;
        for (size_t i = 0; i < samples.count(); ++i) {
          const double b = sample_value(original, samples, c.before, i);
          const double v = sample_value(original, samples, c.kept_value, i);
          const double f = sample_value(original, samples, c.final_value, i);
          if (std::isfinite(b) && std::isfinite(v) && std::isfinite(f)) before.push_back(b), kept.push_back(v), full.push_back(f);
        }
        if (before.size() >= 16) scale = float(fit_extrapolation(before, kept, full));
      }
      any |= scale != 1;
      scales.push_back(scale);
    }
    if (any) out.add(truncate_loop(original, groups[g], k, scales), int(g), k);
  }
}

// For each candidate node: its mean as a constant, and fits of degree 1 and 2 in the inputs
// it depends on that vary (per-pixel ones first, then uniforms such as time; four at most).
void add_value_edits(const Program& original, const std::vector<NodeId>& nodes, const Samples& samples, Candidates& out) {
  const std::vector<uint64_t> deps = input_dependencies(original);
  for (NodeId id : nodes) {
    const Node& node = original.graph[id];
    const std::string where = "line " + std::to_string(node.loc.line) +
                              (node.name ? " '" + original.graph.name_of(id) + "'" : std::string());
    auto value = [&](NodeId n, size_t i) { return sample_value(original, samples, n, i); };
    std::vector<size_t> finite;
    for (size_t i = 0; i < samples.count(); ++i)
      if (std::isfinite(value(id, i))) finite.push_back(i);
    if (finite.size() < 32) continue;
    double mean = 0;
    for (size_t i : finite) mean += value(id, i);
    mean /= double(finite.size());
    Replacement constant;
    constant.node = id;
    constant.value = float(mean);
    out.add(Edit{"value at " + where + " -> constant " + format("%.6g", mean), {constant}, {}});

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
    std::vector<double> x, y;
    for (size_t i : finite) {
      y.push_back(value(id, i));
      for (NodeId in : input_nodes) x.push_back(value(in, i));
    }
    std::string variables;
    for (uint32_t slot : inputs) {
      const InputSlot& in = original.inputs[slot];
      variables += " " + in.name + (in.kind == InputKind::Uniform && in.component == 0 ? "" : "." + std::string(1, "xyzw"[in.component & 3]));
    }
    for (int degree : {1, 2}) {
      if (Polynomial::all_terms(inputs.size(), degree).size() * 4 > y.size()) continue;
      FitOptions fit;
      fit.degree = degree;
      Replacement r;
      r.kind = Replacement::Kind::Polynomial;
      r.node = id;
      r.polynomial = fit_polynomial(x, y, inputs, fit).polynomial;
      out.add(Edit{"value at " + where + " -> degree-" + std::to_string(degree) + " fit in" + variables, {std::move(r)}, {}});
    }
  }
}

struct Scored {
  double cost = 0, mse = 0;
};

// The greedy search over the candidates, then the refinement of its cuts.
class GreedySearch {
 public:
  GreedySearch(const Program& original, const std::vector<LoopGroup>& groups, Candidates& candidates,
               const FrameSet& frames, const std::vector<std::vector<float>>& reference, double original_cost,
               SimplifyResult& result, const std::function<void(const std::string&)>& log)
      : original_(original), groups_(groups), candidates_(candidates), frames_(frames), reference_(reference),
        result_(result), log_(log), original_cost_(original_cost), current_{original_cost_, 0} {
    result_.path.push_back(VariantPoint{{}, 0, original_cost_, 1, 0});
  }

  void run() {
    using Entry = std::pair<double, size_t>;
    std::priority_queue<Entry, std::vector<Entry>, std::greater<>> queue;
    for (size_t i = 0; i < candidates_.edits.size(); ++i) {
      const double r = ratio(score({i}));
      if (std::isfinite(r)) queue.push({r, i});
    }
    std::vector<char> dropped(candidates_.edits.size(), 0);
    while (!within_budget() && !queue.empty()) {
      const auto [stale, i] = queue.top();
      queue.pop();
      if (dropped[i]) continue;
      std::vector<size_t> with = taken_;
      with.push_back(i);
      const Scored s = score(with);
      const double r = ratio(s);
      if (!std::isfinite(r)) continue;
      if (!queue.empty() && r > queue.top().first) {  // no longer the best: back in line
        queue.push({r, i});
        continue;
      }
      // A cut supersedes the cuts of the same loop that keep as many iterations or more: it
      // rewires the same final values, so the earlier cut leaves the list.
      const int g = candidates_.group[i];
      if (g >= 0) {
        for (size_t j = 0; j < candidates_.edits.size(); ++j)
          if (candidates_.group[j] == g && candidates_.kept[j] >= candidates_.kept[i]) dropped[j] = 1;
        std::erase_if(with, [&](size_t j) { return j != i && candidates_.group[j] == g; });
      }
      dropped[i] = 1;
      take(with, s, i, "step " + std::to_string(result_.path.size()));
    }
  }

  // Cuts come in eighths, so the one that reached the budget may cut more than the budget
  // needs: give each plain cut back as many iterations as the budget allows (cost alone,
  // which needs no render, finds how many), and keep that where it lowers the error.
  void refine() {
    for (size_t pos = 0; within_budget() && pos < taken_.size(); ++pos) {
      const size_t i = taken_[pos];
      const int g = candidates_.group[i];
      if (g < 0 || candidates_.edits[i].label.find("extrapolated") != std::string::npos) continue;
      const LoopGroup& group = groups_[size_t(g)];
      auto with_cut = [&](int k) {
        std::vector<Edit> list = result_.edits_of(VariantPoint{taken_});
        list[pos] = truncate_loop(original_, group, k);
        return live_cost(apply_edits(original_, list));
      };
      int lo = candidates_.kept[i], hi = group.iterations - 1;  // lo fits the budget; the most that does?
      while (lo < hi) {
        const int mid = (lo + hi + 1) / 2;
        if (with_cut(mid) <= budget_cost()) lo = mid;
        else hi = mid - 1;
      }
      if (lo == candidates_.kept[i]) continue;
      candidates_.add(truncate_loop(original_, group, lo), g, lo);
      std::vector<size_t> with = taken_;
      with[pos] = candidates_.edits.size() - 1;
      const Scored s = score(with);
      if (s.mse < current_.mse) take(with, s, with[pos], "refined");
    }
  }

  bool within_budget() const { return current_.cost <= budget_cost(); }

 private:
  double budget_cost() const { return result_.budget * original_cost_; }

  Scored score(const std::vector<size_t>& edits) {
    std::vector<Edit> list;
    for (size_t i : edits) list.push_back(candidates_.edits[i]);
    const Program variant = apply_edits(original_, list);
    ++result_.evaluations;
    return Scored{live_cost(variant), frames_.mse(reference_, frames_.colour(variant))};
  }

  // Error added per unit of cost saved; a candidate that saves nothing is dropped. Savings
  // past the budget count for nothing, so that of the edits that reach it the one that adds
  // least error wins, not the one that overshoots most.
  double ratio(const Scored& s) const {
    const double saved = current_.cost - s.cost;
    if (saved <= 1e-9 * original_cost_) return INFINITY;
    return std::max(0.0, s.mse - current_.mse) / std::min(saved, current_.cost - budget_cost());
  }

  // `edit`: the candidate just taken, for the progress line.
  void take(const std::vector<size_t>& edits, const Scored& s, size_t edit, const std::string& what) {
    taken_ = edits;
    current_ = s;
    result_.path.push_back(VariantPoint{taken_, edit, s.cost, s.cost / original_cost_, s.mse});
    if (log_)
      log_("simplify: " + what + ": " + candidates_.edits[edit].label +
           format(" (cost %.3f, MSE %.3g)", s.cost / original_cost_, s.mse));
  }

  const Program& original_;
  const std::vector<LoopGroup>& groups_;
  Candidates& candidates_;
  const FrameSet& frames_;
  const std::vector<std::vector<float>>& reference_;
  SimplifyResult& result_;
  const std::function<void(const std::string&)>& log_;
  double original_cost_;
  Scored current_;
  std::vector<size_t> taken_;
};

}  // namespace

SimplifyResult simplify(const DenoiseScene& scene, const SimplifyOptions& options) {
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
  result.budget = options.budget;
  if (options.compared) {
    const double fraction = estimated_cost(*options.compared) / original_cost;
    if (options.use_compared_cost) result.budget = fraction;
    if (options.log) options.log("simplify: the compared shader costs " + format("%.3f", fraction) + " of the original");
  }

  const std::vector<NodeId> nodes = node_candidates(original, size_t(options.max_node_candidates));
  const std::vector<LoopGroup> groups = loop_groups(original);
  const std::vector<std::pair<size_t, int>> cuts = cut_points(groups);
  const Samples samples = sample_original(original, fit_frames, nodes, groups, cuts, options.max_fit_samples);
  Candidates candidates{result.candidates, {}, {}};
  add_loop_cuts(original, groups, cuts, samples, candidates);
  add_value_edits(original, nodes, samples, candidates);
  if (options.log)
    options.log("simplify: " + std::to_string(result.candidates.size()) + " candidate edits (" +
                std::to_string(cuts.size()) + " loop cuts, " + std::to_string(nodes.size()) +
                " values); estimated cost " + format("%.0f", original_cost));

  GreedySearch search(original, groups, candidates, error_frames, reference, original_cost, result, options.log);
  search.run();
  result.within_budget = search.within_budget();
  search.refine();
  result.chosen = result.path.size() - 1;

  // ꟻLIP and size of every point and of the compared shader, then their times in
  // interleaved rounds (so that a slow moment of the machine slows all of them alike).
  std::vector<Program> variants;
  std::vector<VariantPoint*> points;
  for (VariantPoint& point : result.path) {
    variants.push_back(apply_edits(original, result.edits_of(point)));
    points.push_back(&point);
  }
  if (options.compared) {
    variants.push_back(apply_edits(*options.compared, {}));  // dead nodes dropped, as the others
    points.push_back(&result.compared.emplace());
  }
  for (size_t v = 0; v < variants.size(); ++v) {
    VariantPoint& point = *points[v];
    const auto frames = error_frames.colour(variants[v]);
    point.mse = error_frames.mse(reference, frames);
    point.flip = error_frames.flip(reference, frames);
    point.nodes = variants[v].graph.size();
    point.cost = live_cost(variants[v]);
    point.cost_fraction = point.cost / original_cost;
  }
  std::vector<std::vector<double>> times(variants.size());
  for (int round = 0; round < std::max(1, options.timing_repeats); ++round)
    for (size_t v = 0; v < variants.size(); ++v) {
      double seconds = 0;
      timing_frames.colour(variants[v], &seconds);
      times[v].push_back(seconds);
    }
  for (size_t v = 0; v < variants.size(); ++v) {
    std::sort(times[v].begin(), times[v].end());
    points[v]->seconds = times[v][times[v].size() / 2];
  }
  return result;
}

}  // namespace st
