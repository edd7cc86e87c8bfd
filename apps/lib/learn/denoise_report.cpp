#include "apps/lib/learn/denoise_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "apps/lib/atomic_file.h"
#include "apps/lib/image/plot.h"
#include "apps/lib/learn/model_dir.h"

namespace st {
namespace {

namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, sep)) out.push_back(field);
  if (!line.empty() && line.back() == sep) out.emplace_back();
  return out;
}

double to_number(const std::string& s, const std::string& path) {
  if (s == "nan" || s == "-nan") return kNaN;
  size_t used = 0;
  double v = 0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != s.size()) throw std::runtime_error(path + ": '" + s + "' is not a number");
  return v;
}

std::vector<EpochRow> read_log(const std::string& path) {
  std::istringstream in(read_file(path));
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = split(line, ',');
  auto column = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    return it == header.end() ? -1 : int(it - header.begin());
  };
  const int c_epoch = column("epoch"), c_train = column("train_loss"), c_val = column("validation_loss"),
            c_seconds = column("seconds"), c_step = column("step");
  if (c_epoch < 0 || c_train < 0 || c_val < 0 || c_seconds < 0)
    throw std::runtime_error(path + ": not a training log (header '" + line + "')");
  std::vector<EpochRow> rows;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const std::vector<std::string> f = split(line, ',');
    if (f.size() != header.size()) throw std::runtime_error(path + ": a row has " + std::to_string(f.size()) + " fields");
    EpochRow r;
    r.epoch = int(to_number(f[size_t(c_epoch)], path));
    r.train_loss = to_number(f[size_t(c_train)], path);
    r.validation_loss = to_number(f[size_t(c_val)], path);
    r.seconds = to_number(f[size_t(c_seconds)], path);
    r.step = c_step >= 0 ? long(to_number(f[size_t(c_step)], path)) : 0;
    rows.push_back(r);
  }
  return rows;
}

struct Means {
  double psnr = 0, ssim = 0, flip = 0, mse = 0;
  double input_psnr = 0, input_ssim = 0, input_flip = 0;
  double ss_psnr = 0, ss_ssim = 0, ss_flip = 0, ss_spp = 0;
  int count = 0;
  // Over the images that have them (NaN when none).
  double miss_fraction = kNaN, mse_hit = kNaN, mse_miss = kNaN;
};

// Mean of the finite values of `field` over `tests`; NaN when there are none.
double finite_mean(const std::vector<TestScore>& tests, const std::string& group, double TestScore::*field) {
  double sum = 0;
  int count = 0;
  for (const TestScore& t : tests)
    if ((group.empty() || t.group == group) && std::isfinite(t.*field)) sum += t.*field, ++count;
  return count ? sum / count : kNaN;
}

Means means_of(const std::vector<TestScore>& tests, const std::string& group) {
  Means m;
  for (const TestScore& t : tests) {
    if (!group.empty() && t.group != group) continue;
    m.psnr += t.psnr, m.ssim += t.ssim, m.flip += t.flip, m.mse += t.mse;
    m.input_psnr += t.input_psnr, m.input_ssim += t.input_ssim, m.input_flip += t.input_flip;
    m.ss_psnr += t.ss_psnr, m.ss_ssim += t.ss_ssim, m.ss_flip += t.ss_flip, m.ss_spp += t.ss_spp;
    ++m.count;
  }
  if (m.count == 0) return m;
  m.miss_fraction = 1 - finite_mean(tests, group, &TestScore::hit_fraction);
  m.mse_hit = finite_mean(tests, group, &TestScore::mse_hit);
  m.mse_miss = finite_mean(tests, group, &TestScore::mse_miss);
  for (double* v : {&m.psnr, &m.ssim, &m.flip, &m.mse, &m.input_psnr, &m.input_ssim, &m.input_flip, &m.ss_psnr,
                    &m.ss_ssim, &m.ss_flip, &m.ss_spp})
    *v /= m.count;
  return m;
}

std::string cell(double psnr, double ssim, double flip) {
  if (std::isnan(psnr)) return "–";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2f / %.3f / %.4f", psnr, ssim, flip);
  return buf;
}

std::string percent(double ratio) {
  if (!std::isfinite(ratio)) return "–";
  char buf[16];
  std::snprintf(buf, sizeof buf, "%.0f%%", 100 * ratio);
  return buf;
}

int epochs_run(const ModelRun& r) { return r.log.empty() ? 0 : r.log.back().epoch; }

const ModelRun* find_run(const std::vector<ModelRun>& runs, const std::string& features, int seed) {
  for (const ModelRun& r : runs)
    if (r.features == features && r.seed == seed) return &r;
  return nullptr;
}

// Images on which ours has the lower MSE, of those both models were scored on.
std::pair<int, int> wins(const ModelRun& ours, const ModelRun& rgbx, const std::string& group) {
  int won = 0, paired = 0;
  for (const TestScore& o : ours.tests) {
    if (!group.empty() && o.group != group) continue;
    for (const TestScore& b : rgbx.tests)
      if (b.group == o.group && b.index == o.index) {
        ++paired;
        won += o.mse < b.mse;
      }
  }
  return {won, paired};
}

double best_validation(const ModelRun& r) {
  double best = kNaN;
  for (const EpochRow& e : r.log)
    if (!(e.validation_loss >= best)) best = e.validation_loss;
  return best;
}

struct Ratios {
  double mse = kNaN, flip = kNaN, validation = kNaN;
};

// ours/RGBx of one seed; RGBx from `fallback` when `runs` has none. NaN where not finished.
Ratios ratios(const std::vector<ModelRun>& runs, const std::vector<ModelRun>& fallback, int seed) {
  const ModelRun* ours = find_run(runs, "trace", seed);
  const ModelRun* rgbx = find_run(runs, "rgbx", seed);
  if (!rgbx) rgbx = find_run(fallback, "rgbx", seed);
  Ratios r;
  if (!ours || !rgbx || !ours->finished() || !rgbx->finished()) return r;
  r.validation = best_validation(*ours) / best_validation(*rgbx);
  if (ours->tests.empty() || ours->tests.size() != rgbx->tests.size()) return r;
  const Means o = means_of(ours->tests, ""), b = means_of(rgbx->tests, "");
  r.mse = o.mse / b.mse;
  r.flip = o.flip / b.flip;
  return r;
}

}  // namespace

TestScore parse_test_csv(const std::string& text, const std::string& path) {
  std::istringstream in(text);
  std::string header_line, row_line;
  if (!std::getline(in, header_line) || !std::getline(in, row_line))
    throw std::runtime_error(path + ": expected a header and one row");
  const std::vector<std::string> header = split(header_line, ','), row = split(row_line, ',');
  if (header.size() != row.size()) throw std::runtime_error(path + ": header and row differ in length");
  auto get = [&](const std::string& name, bool required = true) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) {
      if (required) throw std::runtime_error(path + ": no column '" + name + "'");
      return kNaN;
    }
    return to_number(row[size_t(it - header.begin())], path);
  };
  TestScore t;
  const auto view = std::find(header.begin(), header.end(), "view");
  if (view == header.end()) throw std::runtime_error(path + ": no column 'view'");
  static const std::regex kView("(similar|closer|farther)([0-9]+)");
  std::smatch m;
  const std::string v = row[size_t(view - header.begin())];
  if (!std::regex_match(v, m, kView)) throw std::runtime_error(path + ": view '" + v + "' is not a test image");
  t.group = m[1];
  t.index = std::stoi(m[2]);
  t.psnr = get("ours_psnr"), t.ssim = get("ours_ssim"), t.flip = get("ours_flip");
  t.input_psnr = get("input_psnr"), t.input_ssim = get("input_ssim"), t.input_flip = get("input_flip");
  t.ss_psnr = get("ss_psnr"), t.ss_ssim = get("ss_ssim"), t.ss_flip = get("ss_flip"), t.ss_spp = get("ss_spp");
  // Older CSVs lack the MSE columns: recover them from the PSNR (8-bit, data range 1).
  t.mse = get("ours_mse", false);
  if (std::isnan(t.mse)) t.mse = std::pow(10.0, -t.psnr / 10);
  t.input_mse = get("input_mse", false);
  t.ss_mse = get("ss_mse", false);
  t.hit_fraction = get("hit_fraction", false);
  t.mse_hit = get("ours_mse_hit", false);
  t.mse_miss = get("ours_mse_miss", false);
  t.seconds = get("render_s", false) + get("whiten_s", false) + get("network_s", false);
  return t;
}

std::vector<ModelRun> read_shader_runs(const std::string& shader_dir) {
  static const std::regex kName("(trace|rgbx|rgb)-s([0-9]+)");
  std::vector<ModelRun> runs;
  if (!fs::is_directory(shader_dir)) return runs;
  for (const fs::directory_entry& e : fs::directory_iterator(shader_dir)) {
    std::smatch m;
    const std::string name = e.path().filename().string();
    if (!e.is_directory() || !std::regex_match(name, m, kName)) continue;
    ModelRun run;
    run.dir = e.path().string();
    const ModelDir dir{run.dir};
    run.features = m[1];
    run.seed = std::stoi(m[2]);
    const std::string config = dir.config();
    if (!fs::exists(config)) continue;
    try {
      const nlohmann::json stored = nlohmann::json::parse(read_file(config)).at("config");
      run.epochs_planned = stored.at("epochs").get<int>();
      run.task = stored.value("task", std::string("denoise"));
    } catch (const nlohmann::json::exception& ex) {
      throw std::runtime_error(config + ": not a run configuration (" + ex.what() + ")");
    }
    if (fs::exists(dir.log())) run.log = read_log(dir.log());
    if (fs::is_directory(dir.tests()))
      for (const fs::directory_entry& t : fs::directory_iterator(dir.tests()))
        if (t.path().extension() == ".csv") run.tests.push_back(parse_test_csv(read_file(t.path().string()), t.path().string()));
    std::sort(run.tests.begin(), run.tests.end(),
              [](const TestScore& a, const TestScore& b) { return std::tie(a.group, a.index) < std::tie(b.group, b.index); });
    runs.push_back(std::move(run));
  }
  std::sort(runs.begin(), runs.end(),
            [](const ModelRun& a, const ModelRun& b) { return std::tie(a.seed, a.features) < std::tie(b.seed, b.features); });
  return runs;
}

void save_learning_curves(const std::vector<ModelRun>& runs, const std::string& png_path) {
  std::vector<PlotSeries> series;
  for (const ModelRun& run : runs) {
    const bool ours = run.features == "trace";
    PlotSeries validation, train;
    for (const EpochRow& r : run.log) {
      validation.x.push_back(double(r.step));
      validation.y.push_back(r.validation_loss);
    }
    validation.r = ours ? 0.95f : 0.12f, validation.g = ours ? 0.50f : 0.35f, validation.b = ours ? 0.05f : 0.80f;
    validation.dashed = run.seed > 1;
    validation.thickness = 3;
    validation.label = std::string(ours ? "ours" : run.features == "rgbx" ? "RGBX" : "RGB") + " s" + std::to_string(run.seed);
    train = validation;
    train.y.clear();
    for (const EpochRow& r : run.log) train.y.push_back(r.train_loss);
    // The training curve in a lighter shade of the same colour, unlabelled.
    train.r = 0.5f + 0.5f * train.r, train.g = 0.5f + 0.5f * train.g, train.b = 0.5f + 0.5f * train.b;
    train.thickness = 1;
    train.label.clear();
    series.push_back(std::move(train));
    series.push_back(std::move(validation));
  }
  save_plot(png_path, plot_series(series, {"validation loss (thick) and training loss (thin) of each model",
                                           "training step", "loss (log scale)"}));
}

std::string results_markdown(const std::vector<std::pair<std::string, std::vector<ModelRun>>>& shaders,
                             const std::string& preset, bool include_unfinished, bool shared) {
  std::ostringstream md;
  md << "| shader | seed | images | 1 spp input | RGBx | ours | equal-time supersampling (spp) | MSE ours/RGBx | "
        "ꟻLIP ours/RGBx | ours lower MSE |\n|---|---|---|---|---|---|---|---|---|---|\n";
  std::ostringstream groups;
  groups << "| shader | seed | group | images | RGBx | ours | MSE ours/RGBx | ꟻLIP ours/RGBx | ours lower MSE |\n"
            "|---|---|---|---|---|---|---|---|---|\n";
  std::ostringstream split;
  split << "| shader | seed | pixels whose ray misses the geometry | MSE where the rays hit: RGBx, ours (ours/RGBx) | "
           "MSE where they miss: RGBx, ours |\n|---|---|---|---|---|\n";
  bool any_split = false;
  std::vector<double> shader_flip_ratios;
  for (const auto& [shader, runs] : shaders) {
    std::vector<int> seeds;
    for (const ModelRun& r : runs)
      if (std::find(seeds.begin(), seeds.end(), r.seed) == seeds.end()) seeds.push_back(r.seed);
    double flip_ratio_sum = 0;
    int flip_ratio_count = 0;
    for (int seed : seeds) {
      const ModelRun* ours = find_run(runs, "trace", seed);
      const ModelRun* rgbx = find_run(runs, "rgbx", seed);
      auto status = [&](const ModelRun* r) -> std::string {
        if (!r) return "not run";
        if (!r->finished() && !(include_unfinished && !r->tests.empty()))
          return "training (" + std::to_string(epochs_run(*r)) + "/" +
                 std::to_string(r->epochs_planned) + " epochs)";
        return r->tests.empty() ? "trained, not evaluated" : "";
      };
      const std::string ours_status = status(ours), rgbx_status = status(rgbx);
      if (!ours_status.empty() || !rgbx_status.empty()) {
        md << "| " << shader << " | " << seed << " | | | " << (rgbx_status.empty() ? "done" : rgbx_status) << " | "
           << (ours_status.empty() ? "done" : ours_status) << " | | | | |\n";
        continue;
      }
      const Means o = means_of(ours->tests, ""), b = means_of(rgbx->tests, "");
      const auto [won, paired] = wins(*ours, *rgbx, "");
      char ss[96];
      std::snprintf(ss, sizeof ss, "%s (%.0f)", cell(o.ss_psnr, o.ss_ssim, o.ss_flip).c_str(), o.ss_spp);
      std::string label = shader;
      for (const ModelRun* r : {rgbx, ours})
        if (!r->finished())
          label += " (" + std::string(r == ours ? "ours" : "RGBx") + " at epoch " + std::to_string(epochs_run(*r)) +
                   "/" + std::to_string(r->epochs_planned) + ")";
      if (std::isfinite(o.mse_hit) && std::isfinite(b.mse_hit)) {
        any_split = true;
        // No ratio where they miss: RGBx's error there can be exactly 0 (a black background).
        // Where no ray misses (a scene that fills the frame) there is no error there to give.
        char parts[160], miss[64] = "no such pixels";
        if (std::isfinite(o.mse_miss) && std::isfinite(b.mse_miss))
          std::snprintf(miss, sizeof miss, "%.6f, %.6f", b.mse_miss, o.mse_miss);
        std::snprintf(parts, sizeof parts, "%.6f, %.6f (%s) | %s", b.mse_hit, o.mse_hit,
                      percent(o.mse_hit / b.mse_hit).c_str(), miss);
        split << "| " << label << " | " << seed << " | " << percent(o.miss_fraction) << " | " << parts << " |\n";
      }
      md << "| " << label << " | " << seed << " | " << o.count << " | "
         << cell(o.input_psnr, o.input_ssim, o.input_flip) << " | " << cell(b.psnr, b.ssim, b.flip) << " | "
         << cell(o.psnr, o.ssim, o.flip) << " | " << (std::isnan(o.ss_psnr) ? std::string("–") : std::string(ss))
         << " | " << percent(o.mse / b.mse) << " | " << percent(o.flip / b.flip) << " | " << won << "/" << paired
         << " |\n";
      flip_ratio_sum += o.flip / b.flip;
      ++flip_ratio_count;
      for (const char* group : {"similar", "closer", "farther"}) {
        const Means og = means_of(ours->tests, group), bg = means_of(rgbx->tests, group);
        if (og.count == 0 || bg.count == 0) continue;
        const auto [gw, gp] = wins(*ours, *rgbx, group);
        groups << "| " << label << " | " << seed << " | " << group << " | " << og.count << " | "
               << cell(bg.psnr, bg.ssim, bg.flip) << " | " << cell(og.psnr, og.ssim, og.flip) << " | "
               << percent(og.mse / bg.mse) << " | " << percent(og.flip / bg.flip) << " | " << gw << "/" << gp
               << " |\n";
      }
    }
    if (flip_ratio_count) shader_flip_ratios.push_back(flip_ratio_sum / flip_ratio_count);
  }
  bool denoising = true;  // the paper has a mean to compare with for its denoising rows
  for (const auto& [name, runs] : shaders)
    for (const ModelRun& r : runs) denoising = denoising && r.task == "denoise";
  // The mean of ours/RGBx LPIPS over the paper's Table 1 rows of the group: its six
  // per-shader denoising rows, or its three "Shared" rows.
  const char* paper_mean = shared ? " (the paper's Table 1, \"Shared\" rows, LPIPS: 58%)"
                                  : " (the paper's Table 1, denoising rows, LPIPS: 66%)";
  std::ostringstream out;
  out << "Preset `" << preset << "`. Each cell: PSNR (dB) / SSIM / ꟻLIP (lower is better), means over the test "
      << "images of 8-bit images. Ratios are of those means; \"ours lower MSE\" counts the test images on which "
      << "ours has the lower MSE.\n\n"
      << md.str() << "\n";
  if (!shader_flip_ratios.empty()) {
    double sum = 0;
    for (double r : shader_flip_ratios) sum += r;
    out << "Mean ꟻLIP ours/RGBx over " << shader_flip_ratios.size() << " shader(s) (seeds averaged first): **"
        << percent(sum / double(shader_flip_ratios.size())) << "**" << (denoising ? paper_mean : "")
        << ".\n\n";
  }
  out << "Per test group (similar: the training distribution; closer, farther: outside it):\n\n" << groups.str();
  if (any_split)
    out << "\nApart where the rays through the pixel centres hit the scene's geometry and where they miss it "
        << "(there the shader reads 0 in every hit field); means over the test images of each part's MSE:\n\n"
        << split.str();
  return out.str();
}

std::string ablation_markdown(const std::string& base_shader_dir, const std::vector<AblationVariant>& variants) {
  const std::vector<ModelRun> base = read_shader_runs(base_shader_dir);
  std::vector<int> seeds;
  for (const ModelRun& r : base)
    if (std::find(seeds.begin(), seeds.end(), r.seed) == seeds.end()) seeds.push_back(r.seed);
  std::sort(seeds.begin(), seeds.end());
  auto arrow = [](double without, double with) { return percent(without) + " → " + percent(with); };
  std::ostringstream md;
  md << "| item turned off | seed | test MSE ours/RGBx (off → on) | test ꟻLIP ours/RGBx (off → on) | "
        "best validation loss ours/RGBx (off → on) |\n|---|---|---|---|---|\n";
  for (const AblationVariant& v : variants) {
    const std::vector<ModelRun> runs = read_shader_runs(v.shader_dir);
    Ratios off_sum{0, 0, 0}, on_sum{0, 0, 0};
    for (int seed : seeds) {
      const Ratios off = ratios(runs, base, seed), on = ratios(base, base, seed);
      md << "| " << v.item << " | " << seed << " | " << arrow(off.mse, on.mse) << " | " << arrow(off.flip, on.flip)
         << " | " << arrow(off.validation, on.validation) << " |\n";
      off_sum.mse += off.mse, off_sum.flip += off.flip, off_sum.validation += off.validation;
      on_sum.mse += on.mse, on_sum.flip += on.flip, on_sum.validation += on.validation;
    }
    if (seeds.size() > 1) {
      const double n = double(seeds.size());
      md << "| " << v.item << " | mean | " << arrow(off_sum.mse / n, on_sum.mse / n) << " | "
         << arrow(off_sum.flip / n, on_sum.flip / n) << " | " << arrow(off_sum.validation / n, on_sum.validation / n)
         << " |\n";
    }
  }
  return md.str();
}

}  // namespace st
