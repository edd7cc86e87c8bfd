#include "apps/lib/learn/trace_study.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <random>
#include <sstream>

#include "apps/lib/image/plot.h"
#include "apps/lib/learn/denoise_report.h"

namespace st {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Mean test ꟻLIP and time of a variant's `features` models (over their seeds and images).
struct Scores {
  double flip = kNaN, seconds = kNaN;
  int images = 0;
};

Scores scores_of(const std::string& shader_dir, const std::string& features) {
  Scores s;
  if (!std::filesystem::is_directory(shader_dir)) return s;
  double flip = 0, seconds = 0;
  for (const ModelRun& run : read_shader_runs(shader_dir)) {
    if (run.features != features) continue;
    for (const TestScore& t : run.tests) flip += t.flip, seconds += t.seconds, ++s.images;
  }
  if (s.images) s.flip = flip / s.images, s.seconds = seconds / s.images;
  return s;
}

std::string number(double v, const char* format = "%.3f") {
  if (!std::isfinite(v)) return "–";
  char buf[32];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

const char* const kStrategies[] = {"oracle", "uniform", "opponent"};

struct Point {
  double relative_error = kNaN, relative_time = kNaN;
};

void save_figure(const std::string& path, const std::map<std::string, std::map<int, Point>>& points,
                 double full_error, double rgbx_time, int max_divisor) {
  // x = log2(N / T): 0 is the full trace, -1 half of it, ...
  std::vector<PlotSeries> series;
  const float colours[3][3] = {{0.1f, 0.3f, 0.9f}, {0.55f, 0.2f, 0.7f}, {0.85f, 0.15f, 0.1f}};
  for (int s = 0; s < 3; ++s) {
    PlotSeries line;
    line.r = colours[s][0], line.g = colours[s][1], line.b = colours[s][2];
    line.label = kStrategies[s];
    if (const auto it = points.find(kStrategies[s]); it != points.end())
      for (const auto& [divisor, p] : it->second) line.x.insert(line.x.begin(), -std::log2(double(divisor))),
                                                    line.y.insert(line.y.begin(), p.relative_error);
    line.x.push_back(0), line.y.push_back(full_error);  // every strategy ends at the full trace
    series.push_back(line);
  }
  const double left = -std::log2(double(max_divisor));
  // A dashed level across the plot.
  auto level = [&](double y, float r, float g, float b, int thickness, const char* label) {
    PlotSeries line{{}, {}, r, g, b, true, thickness, label};
    for (int i = 0; i <= 40; ++i) line.x.push_back(left * (1 - i / 40.0)), line.y.push_back(y);
    return line;
  };
  series.push_back(level(1, 0.1f, 0.6f, 0.2f, 2, "rgbx error"));
  series.push_back(level(full_error, 0.85f, 0.65f, 0.1f, 2, "full trace error"));
  PlotSeries time{{}, {}, 0, 0, 0, false, 1, "uniform time"};
  if (const auto it = points.find("uniform"); it != points.end())
    for (const auto& [divisor, p] : it->second) time.x.insert(time.x.begin(), -std::log2(double(divisor))),
                                                  time.y.insert(time.y.begin(), p.relative_time);
  time.x.push_back(0), time.y.push_back(1);
  series.push_back(time);
  series.push_back(level(rgbx_time, 0, 0, 0, 1, "rgbx time"));
  save_plot(path, plot_series(series, {"error and time against trace length, relative to RGBx", "log2 of the share of the trace kept",
                                      "relative to RGBx (log scale)"}));
}

}  // namespace

double sign_flip_p_value(const std::vector<double>& x) {
  const size_t n = x.size();
  if (n == 0) return 1;
  double observed = 0;
  for (double v : x) observed += v;
  // Assignments whose sum equals the observed one count as at least it, despite rounding.
  const double slack = 1e-12 * (std::abs(observed) + 1);
  std::vector<bool> flipped(n);
  auto at_least = [&] {
    double sum = 0;
    for (size_t i = 0; i < n; ++i) sum += (flipped[i] ? -1 : 1) * std::abs(x[i]);
    return sum >= observed - slack;
  };
  uint64_t hits = 0, total = 0;
  if (n <= 20) {
    for (uint64_t signs = 0; signs < (uint64_t(1) << n); ++signs, ++total) {
      for (size_t i = 0; i < n; ++i) flipped[i] = (signs >> i) & 1;
      hits += at_least();
    }
  } else {
    std::mt19937_64 rng(20220101);
    for (; total < (uint64_t(1) << 20); ++total) {
      for (size_t i = 0; i < n; ++i) flipped[i] = rng() & 1;
      hits += at_least();
    }
  }
  return double(hits) / double(total);
}

std::string trace_study_markdown(const std::vector<TraceStudy>& studies, const std::string& figure_dir) {
  std::ostringstream md;
  // Pairs (shader, N) -> relative errors by strategy, for the tests.
  std::map<std::pair<std::string, int>, std::map<std::string, double>> paired;
  for (const TraceStudy& study : studies) {
    const Scores full = scores_of(study.full_dir, "trace"), rgbx = scores_of(study.full_dir, "rgbx");
    md << "### " << study.shader << "\n\n"
       << "| model | N / T | test ꟻLIP | relative error (ꟻLIP / RGBx's) | relative time (/ full trace's) | images |\n"
       << "|---|---:|---:|---:|---:|---:|\n";
    auto row = [&](const std::string& name, const std::string& fraction, const Scores& s) {
      md << "| " << name << " | " << fraction << " | " << number(s.flip, "%.4f") << " | " << number(s.flip / rgbx.flip)
         << " | " << number(s.seconds / full.seconds) << " | " << s.images << " |\n";
    };
    row("RGBx", "–", rgbx);
    row("full trace", "1", full);
    std::map<std::string, std::map<int, Point>> points;
    int max_divisor = 2;
    for (const SubsampledRun& r : study.runs) {
      const Scores s = scores_of(r.shader_dir, "trace");
      row(r.strategy, "1/" + std::to_string(r.divisor), s);
      if (s.images == 0) continue;
      points[r.strategy][r.divisor] = {s.flip / rgbx.flip, s.seconds / full.seconds};
      paired[{study.shader, r.divisor}][r.strategy] = s.flip / rgbx.flip;
      max_divisor = std::max(max_divisor, r.divisor);
    }
    md << "\n";
    if (!figure_dir.empty() && full.images && rgbx.images) {
      std::filesystem::create_directories(figure_dir);
      const std::string path = figure_dir + "/" + study.shader + ".png";
      save_figure(path, points, full.flip / rgbx.flip, rgbx.seconds / full.seconds, max_divisor);
      // Linked by its name alone: the markdown is written beside its figures (RESULTS.md).
      md << "![" << study.shader << ": relative error and time against trace length](" << study.shader << ".png)\n\n";
    }
  }

  md << "### Appendix J: is the ordering Oracle < Uniform < Opponent significant?\n\n"
     << "Over every (shader, N) that has both strategies, the ratio of their relative errors; the exact "
        "one-sided sign-flip test of \"the mean log ratio is above 0\" (H0: it is at most 0); "
        "Bonferroni-corrected level 0.05 / 2 = 0.025. With n pairs the smallest p-value the test can "
        "give is 2^-n, so at least 6 pairs are needed to reach the level.\n\n"
     << "| hypothesis | pairs | geometric mean ratio | ratios above 1 | p-value | significant |\n"
     << "|---|---:|---:|---:|---:|---|\n";
  const std::pair<const char*, const char*> tests[] = {{"oracle", "uniform"}, {"uniform", "opponent"}};
  for (const auto& [better, worse] : tests) {
    std::vector<double> logs;
    int above = 0;
    for (const auto& [key, by_strategy] : paired) {
      const auto b = by_strategy.find(better), w = by_strategy.find(worse);
      if (b == by_strategy.end() || w == by_strategy.end()) continue;
      logs.push_back(std::log(w->second / b->second));
      above += logs.back() > 0;
    }
    double mean = 0;
    for (double v : logs) mean += v;
    if (!logs.empty()) mean /= double(logs.size());
    const double p = sign_flip_p_value(logs);
    md << "| " << better << " beats " << worse << " (" << worse << " / " << better << " > 1) | " << logs.size()
       << " | " << (logs.empty() ? "–" : number(std::exp(mean))) << " | " << above << "/" << logs.size() << " | "
       << (logs.empty() ? "–" : number(p, "%.3g")) << " | "
       << (logs.empty() ? "–" : p < 0.025 ? "yes" : "no") << " |\n";
  }
  return md.str();
}

}  // namespace st
