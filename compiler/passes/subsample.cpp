#include "compiler/passes/subsample.h"

#include <algorithm>
#include <cstdlib>
#include <cmath>
#include <fstream>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>

#include "compiler/passes/cluster_channels.h"
#include "compiler/passes/loop_summaries.h"

namespace st {
namespace {

using Kind = SubsampleStrategy::Kind;

// A fully specified generator, so that a stratified selection is the same on every platform.
uint64_t splitmix64(uint64_t& state) {
  uint64_t z = (state += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

int parse_positive(const std::string& k, const std::string& strategy) {
  size_t used = 0;
  int value = 0;
  try {
    value = std::stoi(k, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != k.size() || k.empty() || value < 1)
    throw std::invalid_argument("strategy '" + strategy + ":" + k + "': K must be a positive integer");
  return value;
}

// True if `id` survives a per-iteration rule in every plain loop around it.
template <typename KeepIteration>
bool keep_by_iteration(const Program& program, NodeId id, KeepIteration keep_iteration) {
  LoopContext c = program.graph[id].loop;
  while (c.loop >= 0 && static_cast<size_t>(c.loop) < program.loops.size()) {
    const LoopInfo& info = program.loops[static_cast<size_t>(c.loop)];
    if (info.trace_class != LoopClassOverride::Iterative && !keep_iteration(c.iteration, info.iterations)) return false;
    c = LoopContext{info.parent, info.parent_iteration};
  }
  return true;
}

size_t count_loop_stride(const Program& program, int k) {
  size_t n = 0;
  for (NodeId id : program.trace)
    n += keep_by_iteration(program, id, [k](int it, int) { return it % k == 0; });
  return n;
}

// The largest stride that still leaves at least `target` channels (the uniform step then
// trims to the target); 1 when even every iteration is too few.
int automatic_loop_stride(const Program& program, size_t target) {
  int max_iterations = 1;
  for (const LoopInfo& l : program.loops)
    if (l.trace_class != LoopClassOverride::Iterative) max_iterations = std::max(max_iterations, l.iterations);
  int best_k = 1;
  for (int k = 2; k <= max_iterations; ++k) {
    if (count_loop_stride(program, k) < target) break;  // larger strides only get shorter
    best_k = k;
  }
  return best_k;
}

size_t keep_positions(Program& program, const std::vector<size_t>& positions) {
  std::vector<NodeId> kept;
  kept.reserve(positions.size());
  for (size_t p : positions) kept.push_back(program.trace[p]);
  const size_t removed = program.trace.size() - kept.size();
  program.trace = std::move(kept);
  return removed;
}

size_t uniform_to_target(Program& program, size_t target) {
  return keep_positions(program, uniform_positions(program.trace.size(), target));
}

std::vector<size_t> ranked_positions(const std::vector<double>& scores, size_t target, bool highest) {
  std::vector<size_t> order(scores.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return highest ? scores[a] > scores[b] : scores[a] < scores[b];
  });
  // Unlisted channels (-inf) are never chosen, not even by the Opponent.
  std::vector<size_t> chosen;
  for (size_t p : order) {
    if (chosen.size() >= target) break;
    if (std::isinf(scores[p]) && scores[p] < 0) continue;
    chosen.push_back(p);
  }
  std::sort(chosen.begin(), chosen.end());
  return chosen;
}

}  // namespace

namespace {

// Every strategy, once: its name, its kind, and what may follow the name after a colon.
enum class Parameter { None, OptionalK, File };
struct StrategyForm {
  const char* name;
  Kind kind;
  Parameter parameter;
};
constexpr StrategyForm kStrategies[] = {
    {"uniform", Kind::Uniform, Parameter::None},      {"stratified", Kind::Stratified, Parameter::OptionalK},
    {"loop", Kind::Loop, Parameter::OptionalK},       {"first", Kind::First, Parameter::None},
    {"last", Kind::Last, Parameter::None},            {"first_last", Kind::FirstLast, Parameter::None},
    {"mean_var", Kind::MeanVar, Parameter::None},     {"cluster", Kind::Cluster, Parameter::None},
    {"ranked", Kind::Ranked, Parameter::File},        {"ranked_low", Kind::RankedLow, Parameter::File},
    {"full", Kind::Full, Parameter::None},
};

const StrategyForm* find_strategy(const std::string& name) {
  for (const StrategyForm& f : kStrategies)
    if (name == f.name) return &f;
  return nullptr;
}

std::string form_text(const StrategyForm& f) {
  return std::string(f.name) + (f.parameter == Parameter::OptionalK ? "[:K]" : f.parameter == Parameter::File ? ":FILE" : "");
}

}  // namespace

std::string trace_strategy_forms() {
  std::string text;
  for (size_t i = 0; i < std::size(kStrategies); ++i)
    text += (i == 0 ? "" : i + 1 == std::size(kStrategies) ? " or " : ", ") + form_text(kStrategies[i]);
  return text;
}

std::vector<std::string> trace_strategy_examples(const std::string& importance_file) {
  std::vector<std::string> names;
  for (const StrategyForm& f : kStrategies)
    if (f.parameter != Parameter::File) names.push_back(f.name);
    else if (!importance_file.empty()) names.push_back(std::string(f.name) + ":" + importance_file);
  return names;
}

SubsampleStrategy parse_subsample_strategy(const std::string& text) {
  const size_t colon = text.find(':');
  const std::string name = text.substr(0, colon), parameter = colon == std::string::npos ? "" : text.substr(colon + 1);
  const StrategyForm* form = find_strategy(name);
  if (!form || (form->parameter == Parameter::None && colon != std::string::npos) ||
      (form->parameter == Parameter::File && colon == std::string::npos))
    throw std::invalid_argument("unknown trace strategy '" + text + "' (expected " + trace_strategy_forms() + ")");
  SubsampleStrategy s;
  s.kind = form->kind;
  if (form->parameter == Parameter::OptionalK && colon != std::string::npos) s.k = parse_positive(parameter, name);
  if (form->parameter == Parameter::File) {
    s.file = parameter;
    if (s.file.empty()) throw std::invalid_argument("strategy '" + text + "': missing importance file name");
  }
  return s;
}

std::string split_strategy_and_target(const std::string& text, int* target) {
  std::string strategy = text;
  const size_t first = text.find(':'), last = text.rfind(':');
  const StrategyForm* form = find_strategy(text.substr(0, first));
  const bool has_parameter = form && form->parameter != Parameter::None;
  if (last != std::string::npos && (!has_parameter || last != first)) {
    const std::string tail = text.substr(last + 1);
    char* end = nullptr;
    const long n = std::strtol(tail.c_str(), &end, 10);
    if (!tail.empty() && end && *end == 0 && n > 0 && n < (1L << 24)) {
      if (target) *target = int(n);
      strategy = text.substr(0, last);
    } else if (!has_parameter) {
      throw std::invalid_argument("trace strategy '" + text + "': expected STRATEGY or STRATEGY:TARGET with a positive TARGET");
    }
  }
  parse_subsample_strategy(strategy);  // throws naming the accepted forms
  return strategy;
}

size_t uniform_stride(size_t length, size_t target) {
  if (target == 0 || length <= target) return 1;
  // The two integer strides around length/target; ties go to the longer trace.
  auto kept = [&](size_t n) { return (length + n - 1) / n; };
  auto diff = [&](size_t n) { return kept(n) > target ? kept(n) - target : target - kept(n); };
  const size_t lo = std::max<size_t>(1, length / target), hi = lo + 1;
  return diff(lo) <= diff(hi) ? lo : hi;
}

std::vector<size_t> stratified_positions(size_t length, size_t k, uint64_t seed) {
  std::vector<size_t> positions;
  if (k == 0) return positions;
  uint64_t state = seed;
  for (size_t start = 0; start < length; start += k) {
    const size_t block = std::min(k, length - start);
    positions.push_back(start + size_t(splitmix64(state) % block));
  }
  return positions;
}

std::vector<size_t> uniform_positions(size_t length, size_t target) {
  std::vector<size_t> positions;
  if (target == 0) return positions;
  if (length <= target) {
    positions.resize(length);
    std::iota(positions.begin(), positions.end(), size_t{0});
    return positions;
  }
  const size_t n = uniform_stride(length, target);
  const size_t kept = (length + n - 1) / n;
  if (static_cast<double>(kept > target ? kept - target : target - kept) <= 0.05 * static_cast<double>(target)) {
    for (size_t p = 0; p < length; p += n) positions.push_back(p);
    return positions;
  }
  const double stride = static_cast<double>(length) / static_cast<double>(target);
  for (size_t i = 0; i < target; ++i) positions.push_back(static_cast<size_t>(std::floor(static_cast<double>(i) * stride)));
  return positions;
}

std::vector<double> read_importance_file(const std::string& path, size_t channels) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read importance file");
  std::vector<double> scores(channels, -std::numeric_limits<double>::infinity());
  std::vector<bool> seen(channels, false);
  std::string line;
  size_t line_no = 0, next_index = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (const size_t hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::istringstream fields(line);
    std::vector<std::string> tok;
    for (std::string t; fields >> t;) tok.push_back(t);
    if (tok.empty()) continue;
    auto fail = [&](const std::string& why) {
      throw std::runtime_error(path + ":" + std::to_string(line_no) + ": " + why);
    };
    if (tok.size() > 2) fail("expected 'index score' or 'score'");
    size_t index = next_index;
    double score = 0;
    try {
      size_t used = 0;
      if (tok.size() == 2) {
        const long long i = std::stoll(tok[0], &used);
        if (used != tok[0].size() || i < 0) fail("bad channel index '" + tok[0] + "'");
        index = static_cast<size_t>(i);
      }
      score = std::stod(tok.back(), &used);
      if (used != tok.back().size()) fail("bad score '" + tok.back() + "'");
    } catch (const std::logic_error&) {
      fail("bad number");
    }
    if (index >= channels)
      fail("channel index " + std::to_string(index) + " out of range (the trace has " + std::to_string(channels) +
           " channels)");
    if (seen[index]) fail("channel " + std::to_string(index) + " listed twice");
    if (std::isnan(score)) fail("score is NaN");
    seen[index] = true;
    scores[index] = score;
    next_index = index + 1;
  }
  return scores;
}

namespace {

// `scores`: for the ranked strategies, one importance score per channel of program.trace.
PassOutcome apply_strategy(Program& program, const SubsampleStrategy& strategy, size_t target,
                           const std::vector<double>& scores) {
  PassOutcome out;
  switch (strategy.kind) {
    case Kind::Full:
      break;
    case Kind::Uniform:
      uniform_to_target(program, target);
      break;
    case Kind::Stratified: {
      const size_t k = strategy.k > 0 ? size_t(strategy.k) : uniform_stride(program.trace.size(), target);
      keep_positions(program, stratified_positions(program.trace.size(), k, strategy.seed));
      out.note = "one random channel in every block of " + std::to_string(k);
      break;
    }
    case Kind::Loop: {
      const int k = strategy.k > 0 ? strategy.k : automatic_loop_stride(program, target);
      filter_trace(program, [&](NodeId id) {
        return keep_by_iteration(program, id, [k](int it, int) { return it % k == 0; });
      });
      out.note = "loop iterations with stride " + std::to_string(k);
      uniform_to_target(program, target);
      break;
    }
    case Kind::First:
    case Kind::Last:
    case Kind::FirstLast: {
      const Kind kind = strategy.kind;
      filter_trace(program, [&](NodeId id) {
        return keep_by_iteration(program, id, [kind](int it, int n) {
          const bool first = it == 0, last = it == n - 1;
          return kind == Kind::First ? first : kind == Kind::Last ? last : first || last;
        });
      });
      uniform_to_target(program, target);
      break;
    }
    case Kind::MeanVar:
      out.note = summarise_loops(program).note;
      uniform_to_target(program, target);
      break;
    case Kind::Cluster:
      if (program.trace.size() > target)
        keep_positions(program, strategy.sampler ? cluster_representatives(strategy.sampler(program), program.trace.size(), target)
                                                 : cluster_representatives(program, target));
      break;
    case Kind::Ranked:
    case Kind::RankedLow: {
      keep_positions(program, ranked_positions(scores, target, strategy.kind == Kind::Ranked));
      break;
    }
  }
  return out;
}

// Puts the protected channels back among the strategy's result, each where it stood in the
// trace order before: a result channel with an original position p is preceded by every
// protected channel from before p. Channels a strategy added (no position) stay in place.
std::vector<NodeId> merge_protected(const std::vector<NodeId>& result, const std::vector<NodeId>& protected_nodes,
                                    const std::unordered_map<NodeId, size_t>& position) {
  std::vector<NodeId> merged;
  merged.reserve(result.size() + protected_nodes.size());
  size_t next = 0;
  for (NodeId id : result) {
    if (const auto it = position.find(id); it != position.end())
      while (next < protected_nodes.size() && position.at(protected_nodes[next]) < it->second)
        merged.push_back(protected_nodes[next++]);
    merged.push_back(id);
  }
  while (next < protected_nodes.size()) merged.push_back(protected_nodes[next++]);
  return merged;
}

}  // namespace

PassOutcome subsample_trace(Program& program, const SubsampleStrategy& strategy, int target_length) {
  const size_t target = static_cast<size_t>(std::max(0, target_length));
  const size_t before = program.trace.size();
  if (strategy.kind == Kind::Full) return {};

  // The outputs (colour and every aux feature) are always kept, and count against the
  // target: "ours" then sees everything RGBx sees, as in the released implementation.
  std::unordered_set<NodeId> outputs;
  if (strategy.keep_outputs)
    for (const Output& o : program.outputs) outputs.insert(o.components.begin(), o.components.end());
  // An importance file scores the channels of the whole trace.
  const bool ranked = strategy.kind == Kind::Ranked || strategy.kind == Kind::RankedLow;
  const std::vector<double> all_scores = ranked ? read_importance_file(strategy.file, before) : std::vector<double>{};
  std::unordered_map<NodeId, size_t> position;
  std::vector<NodeId> protected_nodes, rest;
  std::vector<double> rest_scores;
  for (size_t i = 0; i < program.trace.size(); ++i) {
    const NodeId id = program.trace[i];
    position.emplace(id, i);
    const bool is_output = outputs.count(id) > 0;
    (is_output ? protected_nodes : rest).push_back(id);
    if (ranked && !is_output) rest_scores.push_back(all_scores[i]);
  }
  program.trace = std::move(rest);
  const size_t rest_target = target > protected_nodes.size() ? target - protected_nodes.size() : 0;
  PassOutcome out = apply_strategy(program, strategy, rest_target, rest_scores);
  program.trace = merge_protected(program.trace, protected_nodes, position);
  if (!protected_nodes.empty())
    out.note += (out.note.empty() ? "" : "; ") + std::to_string(protected_nodes.size()) + " output channels kept";
  // mean_var may add channels; report the net change.
  out.removed = before > program.trace.size() ? before - program.trace.size() : 0;
  return out;
}

}  // namespace st
