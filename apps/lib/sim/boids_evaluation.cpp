#include "apps/lib/sim/boids_evaluation.h"

#include <cmath>
#include <filesystem>
#include <functional>
#include <iomanip>
#include <ostream>
#include <random>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "apps/lib/atomic_file.h"
#include "apps/lib/image/plot.h"
#include "apps/lib/learn/model_dir.h"
#include "apps/lib/progress.h"
#include "apps/lib/sim/boids_model.h"
#include "apps/lib/sim/boids_training.h"
#include "nn/checkpoint.h"

namespace st {

namespace {

// What decides the test set: models that differ here were not tested on the same data.
nlohmann::json data_key(const BoidsConfig& c) {
  nlohmann::json j = to_json(c);
  for (const char* field : {"features", "first_width", "io_first_width", "batch", "epochs", "steps_per_epoch",
                            "learning_rate", "whitening_samples", "validation_spacing", "seed"})
    j.erase(field);
  return j;
}

// Positions and velocities each scaled by their standard deviation over the training states.
struct StateScale {
  double position = 1, velocity = 1;
};

StateScale state_scale(const BoidsTrajectories& t) {
  double sum[4] = {}, square[4] = {};
  const size_t n = t.states.size() / kAgentStateSize;
  for (size_t i = 0; i < n; ++i)
    for (int j = 0; j < kAgentStateSize; ++j) {
      const double v = t.states[i * kAgentStateSize + j];
      sum[j] += v, square[j] += v * v;
    }
  double var[4];
  for (int j = 0; j < 4; ++j) var[j] = square[j] / double(n) - (sum[j] / double(n)) * (sum[j] / double(n));
  return {std::sqrt(0.5 * (var[0] + var[1])), std::sqrt(0.5 * (var[2] + var[3]))};
}

// Per flock: the normalised error and the squared position error summed over the boids.
void flock_errors(const std::vector<float>& state, const std::vector<float>& truth, int boids, const StateScale& s,
                  std::vector<double>& error, std::vector<double>& position_square) {
  const size_t flocks = state.size() / (size_t(boids) * kAgentStateSize);
  error.assign(flocks, 0);
  position_square.assign(flocks, 0);
  for (size_t f = 0; f < flocks; ++f)
    for (int b = 0; b < boids; ++b)
      for (int j = 0; j < kAgentStateSize; ++j) {
        const size_t i = (f * boids + size_t(b)) * kAgentStateSize + size_t(j);
        const double d = double(state[i]) - truth[i];
        error[f] += d * d / (j < 2 ? s.position * s.position : s.velocity * s.velocity);
        if (j < 2) position_square[f] += d * d;
      }
  for (size_t f = 0; f < flocks; ++f) {
    error[f] /= double(boids) * kAgentStateSize;
    position_square[f] /= boids;
  }
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? std::nan("") : s / double(v.size());
}

using StepFunction = std::function<std::vector<float>(const std::vector<float>&, const std::vector<int>&)>;

std::vector<float> gather_states(const BoidsTrajectories& data, const std::vector<BoidsSample>& starts, int offset_steps) {
  std::vector<float> states(starts.size() * data.flock_size());
  for (size_t i = 0; i < starts.size(); ++i) {
    const float* s = data.state(starts[i].flock, starts[i].start + offset_steps);
    std::copy(s, s + data.flock_size(), states.begin() + i * data.flock_size());
  }
  return states;
}

std::string method_name(const BoidsConfig& c) {
  return (c.features == "trace" ? std::string("ours") : std::string("I/O")) + " s" + std::to_string(c.seed);
}

}  // namespace

BoidsReport evaluate_boids(const std::vector<std::string>& model_dirs, int threads, std::ostream* log) {
  if (model_dirs.empty()) throw std::invalid_argument("evaluate_boids: no model");
  std::vector<std::unique_ptr<BoidsModel>> models;
  for (const std::string& dir_path : model_dirs) {
    const ModelDir dir{dir_path};
    if (!std::filesystem::exists(dir.config())) throw std::runtime_error(dir_path + ": no config.json (not a model directory)");
    const nlohmann::json j = nlohmann::json::parse(read_file(dir.config()));
    if (j.value("task", "") != "boids") throw std::runtime_error(dir_path + " is not a boids model");
    const BoidsConfig config = boids_config_from_json(j);
    if (!models.empty() && data_key(config) != data_key(models[0]->config()))
      throw std::runtime_error(dir_path + " was trained on other boids data than " + model_dirs[0] +
                               " (their test sets would differ)");
    const std::string checkpoint = dir.checkpoint_to_run();
    if (checkpoint.empty()) throw std::runtime_error(dir_path + ": no checkpoint (train it first)");
    auto model = std::make_unique<BoidsModel>(config, threads);
    model->set_whitening(WhiteningStats::load(dir.whitening()));
    load_checkpoint(checkpoint, model->net());
    models.push_back(std::move(model));
  }
  const BoidsConfig& c = models[0]->config();
  const Simulator& simulator = models[0]->simulator();
  const StateScale scale = state_scale(boids_trajectories(c, simulator, BoidsSplit::Train, log));
  const BoidsTrajectories test = boids_trajectories(c, simulator, BoidsSplit::Test, log);
  const int rollout_span = c.rollout_steps * c.rollout_m;
  if (test.steps < c.test_m_max || test.steps < rollout_span)
    throw std::runtime_error("boids: the test trajectories are shorter than the test's steps");
  std::mt19937_64 rng(derive_simulation_seed(c.data_seed, 4));
  std::vector<BoidsSample> single_starts(size_t(c.test_starts)), rollout_starts(size_t(c.rollouts));
  for (BoidsSample& s : single_starts)
    s = {std::uniform_int_distribution<int>(0, test.flocks - 1)(rng),
         std::uniform_int_distribution<int>(0, test.steps - c.test_m_max)(rng), 0};
  for (BoidsSample& s : rollout_starts)
    s = {std::uniform_int_distribution<int>(0, test.flocks - 1)(rng),
         std::uniform_int_distribution<int>(0, test.steps - rollout_span)(rng), 0};

  BoidsReport report;
  report.m_lo = c.m_lo, report.m_hi = c.m_hi, report.rollout_m = c.rollout_m, report.boids = c.boids;
  report.position_scale = scale.position, report.velocity_scale = scale.velocity;
  std::vector<std::pair<std::string, StepFunction>> methods;
  methods.emplace_back("coarse", [&](const std::vector<float>& states, const std::vector<int>& m) {
    std::vector<float> dt(m.size()), next;
    for (size_t i = 0; i < m.size(); ++i) dt[i] = boids_step_length(m[i]);
    simulator.step(states, dt, next);
    return next;
  });
  for (auto& model : models)
    methods.emplace_back(method_name(model->config()), [&model](const std::vector<float>& states, const std::vector<int>& m) {
      return model->predict(states, m);
    });

  const std::vector<float> single_inputs = gather_states(test, single_starts, 0);
  std::vector<double> error, position_square;
  for (size_t mi = 0; mi < methods.size(); ++mi) {
    const auto& [name, step] = methods[mi];
    BoidsMethodScores scores;
    scores.name = name;
    scores.seed = mi == 0 ? -1 : long(models[mi - 1]->config().seed);
    for (int m = 1; m <= c.test_m_max; ++m) {
      const std::vector<float> next = step(single_inputs, std::vector<int>(single_starts.size(), m));
      flock_errors(next, gather_states(test, single_starts, m), c.boids, scale, error, position_square);
      scores.single_step.push_back(mean(error));
      scores.position_rmse.push_back(std::sqrt(mean(position_square)));
      if (log) progress(log, "  " + name + ": single steps, m = " + std::to_string(m), false);
    }
    std::vector<float> state = gather_states(test, rollout_starts, 0);
    auto record_path = [&](const std::vector<float>& s) {
      for (int b = 0; b < c.boids; ++b)
        for (int j = 0; j < 2; ++j) scores.path.push_back(s[size_t(b) * kAgentStateSize + size_t(j)]);
    };
    record_path(state);
    for (int k = 1; k <= c.rollout_steps; ++k) {
      state = step(state, std::vector<int>(rollout_starts.size(), c.rollout_m));
      flock_errors(state, gather_states(test, rollout_starts, k * c.rollout_m), c.boids, scale, error, position_square);
      scores.rollout.push_back(mean(error));
      record_path(state);
      if (log) progress(log, "  " + name + ": rollouts, step " + std::to_string(k), false);
    }
    if (log) progress(log, "  " + name + ": scored", true);
    report.methods.push_back(std::move(scores));
  }
  for (int k = 0; k <= c.rollout_steps; ++k) {
    const float* s = test.state(rollout_starts[0].flock, rollout_starts[0].start + k * c.rollout_m);
    for (int b = 0; b < c.boids; ++b)
      for (int j = 0; j < 2; ++j) report.fine_path.push_back(s[size_t(b) * kAgentStateSize + size_t(j)]);
  }
  return report;
}

namespace {

constexpr size_t kPictureSteps = 80;

struct Colour {
  float r, g, b;
};
Colour method_colour(const std::string& name, size_t index) {
  if (name == "coarse") return {0.55f, 0.55f, 0.55f};
  if (name.rfind("ours", 0) == 0) return index % 2 ? Colour{0.12f, 0.35f, 0.80f} : Colour{0.35f, 0.6f, 0.95f};
  return index % 2 ? Colour{0.85f, 0.15f, 0.12f} : Colour{0.95f, 0.45f, 0.35f};
}

// Means of the single-step errors over m inside and outside the training range.
std::pair<double, double> range_means(const BoidsReport& r, const BoidsMethodScores& s) {
  double in = 0, out = 0;
  int n_in = 0, n_out = 0;
  for (size_t i = 0; i < s.single_step.size(); ++i) {
    const int m = int(i) + 1;
    if (m >= r.m_lo && m <= r.m_hi) in += s.single_step[i], ++n_in;
    else out += s.single_step[i], ++n_out;
  }
  return {n_in ? in / n_in : std::nan(""), n_out ? out / n_out : std::nan("")};
}

}  // namespace

std::string boids_summary_markdown(const BoidsReport& r) {
  std::ostringstream s;
  s << std::setprecision(4);
  const size_t rollout_m_index = size_t(r.rollout_m - 1);
  s << "| method | single step, m in [" << r.m_lo << ", " << r.m_hi << "] | single step, other m | position RMSE at m = "
    << r.rollout_m << " | rollout error after " << (r.methods.empty() ? 0 : r.methods[0].rollout.size())
    << " steps of m = " << r.rollout_m << " | single step in range / coarse |\n|---|---|---|---|---|---|\n";
  const double coarse_in = r.methods.empty() ? 1 : range_means(r, r.methods[0]).first;
  for (const BoidsMethodScores& m : r.methods) {
    const auto [in, out] = range_means(r, m);
    s << "| " << m.name << " | " << in << " | " << out << " | "
      << (rollout_m_index < m.position_rmse.size() ? m.position_rmse[rollout_m_index] : std::nan("")) << " | "
      << (m.rollout.empty() ? std::nan("") : m.rollout.back()) << " | " << std::setprecision(3)
      << 100 * in / coarse_in << "% |\n"
      << std::setprecision(4);
  }
  // How the rollouts drift: the error after some of their steps, and for each method the
  // share of the step multipliers 1..test_m_max where its single step is the best of the
  // coarse step and the models of its seed.
  const size_t steps = r.methods.empty() ? 0 : r.methods[0].rollout.size();
  std::vector<size_t> marks;
  for (size_t k : {size_t(1), size_t(10), size_t(40), size_t(80), steps})
    if (k >= 1 && k <= steps && (marks.empty() || marks.back() < k)) marks.push_back(k);
  s << "\n| method | best single step (of the coarse step and its seed's models) at m = 1.." << (r.methods.empty() ? 0 : r.methods[0].single_step.size());
  for (size_t k : marks) s << " | rollout error after " << k << " steps";
  s << " |\n|---|---";
  for (size_t i = 0; i < marks.size(); ++i) s << "|---";
  s << "|\n";
  for (size_t mi = 0; mi < r.methods.size(); ++mi) {
    const BoidsMethodScores& m = r.methods[mi];
    int best = 0;
    for (size_t i = 0; i < m.single_step.size(); ++i) {
      bool lowest = true;
      for (const BoidsMethodScores& other : r.methods)
        if (&other != &m && (other.seed == -1 || m.seed == -1 || other.seed == m.seed) &&
            other.single_step[i] <= m.single_step[i])
          lowest = false;
      best += lowest;
    }
    s << "| " << m.name << " | " << best << " of " << m.single_step.size();
    for (size_t k : marks) s << " | " << m.rollout[k - 1];
    s << " |\n";
  }
  s << std::setprecision(4) << "\nErrors are squared differences divided by the square of the training trajectories' "
       "standard deviation: of positions "
    << r.position_scale << " world units, of velocities " << r.velocity_scale << " world units per second.\n";
  return s.str();
}

void write_boids_report(const BoidsReport& r, const std::string& out_dir) {
  std::filesystem::create_directories(out_dir);
  std::ostringstream single, rollout;
  single << "m" << std::setprecision(7);
  rollout << "step" << std::setprecision(7);
  for (const BoidsMethodScores& m : r.methods) single << ',' << m.name << ',' << m.name << " position_rmse";
  for (const BoidsMethodScores& m : r.methods) rollout << ',' << m.name;
  single << '\n';
  rollout << '\n';
  const size_t ms = r.methods.empty() ? 0 : r.methods[0].single_step.size();
  for (size_t i = 0; i < ms; ++i) {
    single << i + 1;
    for (const BoidsMethodScores& m : r.methods) single << ',' << m.single_step[i] << ',' << m.position_rmse[i];
    single << '\n';
  }
  const size_t steps = r.methods.empty() ? 0 : r.methods[0].rollout.size();
  for (size_t k = 0; k < steps; ++k) {
    rollout << k + 1;
    for (const BoidsMethodScores& m : r.methods) rollout << ',' << m.rollout[k];
    rollout << '\n';
  }
  write_file_atomic(out_dir + "/single_step.csv", single.str());
  write_file_atomic(out_dir + "/rollout.csv", rollout.str());
  write_file_atomic(out_dir + "/summary.md", boids_summary_markdown(r));

  // Figure 7b: error against the step multiplier, the training range between grey lines.
  std::vector<PlotSeries> series;
  double lo = INFINITY, hi = 0;
  for (const BoidsMethodScores& m : r.methods)
    for (double v : m.single_step)
      if (v > 0 && std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  for (const int edge : {r.m_lo, r.m_hi}) {
    PlotSeries line;
    line.x = {double(edge), double(edge)};
    line.y = {lo, hi};
    line.r = line.g = line.b = 0.8f;
    line.thickness = 1;
    series.push_back(line);
  }
  for (size_t i = 0; i < r.methods.size(); ++i) {
    const BoidsMethodScores& m = r.methods[i];
    PlotSeries s;
    for (size_t k = 0; k < m.single_step.size(); ++k) {
      s.x.push_back(double(k + 1));
      s.y.push_back(m.single_step[k]);
    }
    const Colour c = method_colour(m.name, i);
    s.r = c.r, s.g = c.g, s.b = c.b;
    s.dashed = m.name == "coarse";
    s.label = m.name;
    series.push_back(s);
  }
  save_plot(out_dir + "/error_by_step.png",
            plot_series(series, {"single-step error by step size (grey lines: the training range)", "m, fine steps per coarse step",
                                 "error (log scale)"}));

  // Figure 7a: one rollout, each method's boids from the same start, over its first 80
  // steps as the paper's figure (longer paths cross the world and hide each other).
  std::vector<PlotPath> paths;
  auto add_paths = [&](const std::vector<float>& path, Colour c, const std::string& label) {
    const size_t frames = std::min<size_t>(path.size() / (size_t(r.boids) * 2), kPictureSteps + 1);
    for (int b = 0; b < r.boids; ++b) {
      PlotPath p;
      for (size_t k = 0; k < frames; ++k) {
        p.x.push_back(path[(k * r.boids + size_t(b)) * 2]);
        p.y.push_back(path[(k * r.boids + size_t(b)) * 2 + 1]);
      }
      p.r = c.r, p.g = c.g, p.b = c.b;
      if (b == 0) p.label = label;
      paths.push_back(std::move(p));
    }
  };
  add_paths(r.fine_path, {0.1f, 0.65f, 0.2f}, "fine");
  for (size_t i = 0; i < r.methods.size(); ++i) add_paths(r.methods[i].path, method_colour(r.methods[i].name, i), r.methods[i].name);
  save_plot(out_dir + "/rollout.png", plot_paths(paths, -96, 96, -64, 64));
}

}  // namespace st
