#include "apps/lib/sim/fluid_evaluation.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <memory>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "apps/lib/atomic_file.h"
#include "apps/lib/image/flip.h"
#include "apps/lib/learn/trace_study.h"
#include "apps/lib/learn/model_dir.h"
#include "apps/lib/sim/fluid_model.h"
#include "apps/lib/sim/fluid_training.h"
#include "nn/checkpoint.h"
#include "runtime/image_io.h"

namespace st {

namespace {

// What decides the test set: everything but the features, the training seed and the loss's
// weights.
nlohmann::json data_key(const FluidConfig& c) {
  nlohmann::json j = to_json(c);
  for (const char* field : {"features", "seed", "dye_weight"}) j.erase(field);
  return j;
}

std::string method_name(const FluidConfig& c) {
  std::ostringstream weight;
  if (c.dye_weight != 1) weight << " dye x" << c.dye_weight;
  return (c.features == "trace" ? std::string("ours") : std::string("I/O")) + " s" + std::to_string(c.seed) + weight.str();
}

// A prediction in physical units: substeps dye frames (3 planes each), then the 4 state planes.
using Physical = std::vector<float>;

// One sample's picture: dye frame `k` of `p`, 3 planes with rows from the top.
std::vector<float> picture_of(const Physical& p, int k, int grid) {
  const size_t cells = size_t(grid) * grid;
  std::vector<float> out(3 * cells);
  for (int j = 0; j < 3; ++j)
    for (int y = 0; y < grid; ++y)
      for (int x = 0; x < grid; ++x)
        out[size_t(j) * cells + size_t(grid - 1 - y) * grid + x] = p[(size_t(k) * 3 + j) * cells + size_t(y) * grid + x];
  return out;
}

}  // namespace

FluidReport evaluate_fluid(const std::vector<std::string>& model_dirs, int threads, std::ostream* log) {
  if (model_dirs.empty()) throw std::invalid_argument("evaluate_fluid: no model");
  std::vector<std::unique_ptr<FluidModel>> models;
  for (const std::string& dir_path : model_dirs) {
    const ModelDir dir{dir_path};
    if (!std::filesystem::exists(dir.config())) throw std::runtime_error(dir_path + ": no config.json (not a model directory)");
    const nlohmann::json j = nlohmann::json::parse(read_file(dir.config()));
    if (j.value("task", "") != "fluid") throw std::runtime_error(dir_path + " is not a fluid model");
    const FluidConfig config = fluid_config_from_json(j);
    if (!models.empty() && data_key(config) != data_key(models[0]->config()))
      throw std::runtime_error(dir_path + " was trained on other fluid data than " + model_dirs[0] +
                               " (their test sets would differ)");
    const std::string checkpoint = dir.checkpoint_to_run();
    if (checkpoint.empty()) throw std::runtime_error(dir_path + ": no checkpoint (train it first)");
    auto model = std::make_unique<FluidModel>(config, threads);
    model->set_whitening(WhiteningStats::load(dir.whitening()));
    load_checkpoint(checkpoint, model->net());
    models.push_back(std::move(model));
  }
  const FluidConfig& c = models[0]->config();
  const FluidSequences test = fluid_sequences(c, models[0]->simulator(), FluidSplit::Test, log);
  const std::vector<FluidSample> samples = spaced_fluid_samples(test, c.substeps, c.test_spacing);
  if (samples.empty()) throw std::runtime_error("fluid: the test sequences are shorter than a coarse step");
  const int grid = c.grid, substeps = c.substeps, outputs = fluid_output_channels(c);
  const size_t cells = size_t(grid) * grid, values = size_t(outputs) * cells;
  const size_t dye_values = size_t(substeps) * 3 * cells;

  // The references in physical units, and the end state's variance per channel.
  std::vector<Physical> references;
  double variance[kFluidStateChannels] = {};
  for (const FluidSample& s : samples) {
    Physical r(values);
    for (int k = 0; k < substeps; ++k)
      for (int j = 0; j < 3; ++j)
        for (size_t cell = 0; cell < cells; ++cell)
          r[(size_t(k) * 3 + j) * cells + cell] = test.frame(s.sequence, s.frame + k + 1).dye[cell * 4 + j];
    for (int j = 0; j < kFluidStateChannels; ++j)
      for (size_t cell = 0; cell < cells; ++cell)
        r[dye_values + size_t(j) * cells + cell] = test.frame(s.sequence, s.frame + substeps).fluid[cell * 4 + j];
    references.push_back(std::move(r));
  }
  for (int j = 0; j < kFluidStateChannels; ++j) {
    double sum = 0, squares = 0;
    for (const Physical& r : references)
      for (size_t cell = 0; cell < cells; ++cell) {
        const double v = r[dye_values + size_t(j) * cells + cell];
        sum += v, squares += v * v;
      }
    const double n = double(references.size() * cells), mean = sum / n;
    variance[j] = std::max(squares / n - mean * mean, 1e-12);
  }

  FluidReport report;
  report.grid = grid, report.substeps = substeps, report.samples = int(samples.size());
  report.reference_picture = picture_of(references[0], substeps - 1, grid);
  auto score = [&](FluidMethodScores& m, const std::vector<Physical>& predictions) {
    m.dye_mse_by_frame.assign(size_t(substeps), 0.0);
    for (size_t i = 0; i < samples.size(); ++i) {
      const Physical& p = predictions[i];
      const Physical& r = references[i];
      double dye = 0, state = 0, flip = 0;
      for (int k = 0; k < substeps; ++k) {
        double sum = 0;
        for (size_t v = size_t(k) * 3 * cells; v < size_t(k + 1) * 3 * cells; ++v) sum += (p[v] - r[v]) * (p[v] - r[v]);
        const double mse = sum / double(3 * cells);
        m.dye_mse_by_frame[size_t(k)] += mse / double(samples.size());
        dye += mse / substeps;
        const std::span<const float> rp(r.data() + size_t(k) * 3 * cells, 3 * cells);
        const std::span<const float> pp(p.data() + size_t(k) * 3 * cells, 3 * cells);
        flip += flip_ldr({rp, grid, grid}, {pp, grid, grid}).mean / substeps;
      }
      for (int j = 0; j < kFluidStateChannels; ++j) {
        double sum = 0;
        for (size_t cell = 0; cell < cells; ++cell) {
          const double d = p[dye_values + size_t(j) * cells + cell] - r[dye_values + size_t(j) * cells + cell];
          sum += d * d;
        }
        state += sum / double(cells) / variance[j] / kFluidStateChannels;
      }
      m.dye_mse += dye / double(samples.size());
      m.state_error += state / double(samples.size());
      m.flip += flip / double(samples.size());
      m.sample_loss.push_back(dye + state);
    }
    m.loss = m.dye_mse + m.state_error;
    m.picture = picture_of(predictions[0], substeps - 1, grid);
  };

  // Every method's predictions in physical units: the coarse step (model 0's base) and each model.
  auto physical = [&](const FluidModel& model, const Tensor& t, int b) {
    Physical p(t.data() + size_t(b) * values, t.data() + size_t(b + 1) * values);
    for (int j = 0; j < kFluidStateChannels; ++j)
      for (size_t cell = 0; cell < cells; ++cell) {
        float& v = p[dye_values + size_t(j) * cells + cell];
        v = model.denormalise_state(j, v);
      }
    return p;
  };
  std::vector<Physical> coarse;
  for (size_t mi = 0; mi < models.size(); ++mi) {
    FluidModel& model = *models[mi];
    std::vector<Physical> predictions;
    for (size_t first = 0; first < samples.size(); first += size_t(c.batch)) {
      const std::vector<FluidSample> batch(samples.begin() + long(first),
                                           samples.begin() + long(std::min(samples.size(), first + size_t(c.batch))));
      const FluidModel::Step step = model.coarse_step(test, batch);
      const Tensor prediction = model.predict(step);
      for (int b = 0; b < int(batch.size()); ++b) {
        predictions.push_back(physical(model, prediction, b));
        if (mi == 0) coarse.push_back(physical(model, step.base, b));
      }
    }
    if (mi == 0) {
      FluidMethodScores m;
      m.name = "coarse";
      score(m, coarse);
      report.methods.push_back(std::move(m));
    }
    FluidMethodScores m;
    m.name = method_name(model.config());
    m.seed = long(model.config().seed);
    m.dye_weight = model.config().dye_weight;
    score(m, predictions);
    report.methods.push_back(std::move(m));
    if (log) *log << "  scored " << report.methods.back().name << "\n";
  }
  return report;
}

std::string fluid_summary_markdown(const FluidReport& r) {
  // Ratios are to the I/O baseline of the same seed where there is one.
  auto baseline_of = [&](const FluidMethodScores& m) -> const FluidMethodScores* {
    for (const FluidMethodScores& o : r.methods)
      if (o.seed == m.seed && o.name.rfind("I/O", 0) == 0 && o.dye_weight == m.dye_weight) return &o;
    return nullptr;
  };
  std::ostringstream s;
  s << std::setprecision(4);
  s << "Fluid test: " << r.samples << " coarse steps of " << r.substeps << " fine frames on a " << r.grid << "x"
    << r.grid << " grid. Loss = dye MSE (mean over the fine frames) + end-state error (per-channel variance units); "
    << "ꟻLIP of the dye, mean over the fine frames. p: the one-sided p-value of the exact sign-flip test on the "
    << "per-step log ratios of the losses (steps of one sequence are neighbours in time, not independent draws: "
    << "read it as a summary of the counts, not as a significance level).\n\n";
  s << "| method | loss | dye MSE | end-state error | ꟻLIP | loss / I/O | ꟻLIP / I/O | steps with lower loss than I/O | "
       "p (lower loss than I/O) |\n";
  s << "|---|---|---|---|---|---|---|---|---|\n";
  for (const FluidMethodScores& m : r.methods) {
    s << "| " << m.name << " | " << m.loss << " | " << m.dye_mse << " | " << m.state_error << " | " << m.flip << " | ";
    const FluidMethodScores* io = baseline_of(m);
    if (io && io != &m) {
      int lower = 0;
      std::vector<double> log_ratios;  // above 0 where this method's loss is the lower
      for (size_t i = 0; i < m.sample_loss.size(); ++i) {
        lower += m.sample_loss[i] < io->sample_loss[i];
        log_ratios.push_back(std::log(io->sample_loss[i] / m.sample_loss[i]));
      }
      s << std::fixed << std::setprecision(0) << 100 * m.loss / io->loss << "% | " << 100 * m.flip / io->flip << "% | "
        << lower << "/" << m.sample_loss.size() << " | " << std::setprecision(3) << sign_flip_p_value(log_ratios)
        << " |\n" << std::defaultfloat << std::setprecision(4);
    } else {
      s << " | | | |\n";
    }
  }
  return s.str();
}

void write_fluid_report(const FluidReport& r, const std::string& out_dir) {
  std::filesystem::create_directories(out_dir);
  std::ostringstream csv;
  csv << "method,sample,loss\n" << std::setprecision(9);
  for (const FluidMethodScores& m : r.methods)
    for (size_t i = 0; i < m.sample_loss.size(); ++i) csv << m.name << ',' << i << ',' << m.sample_loss[i] << '\n';
  write_file_atomic(out_dir + "/scores.csv", csv.str());
  std::ostringstream frames;
  frames << "method";
  for (int k = 1; k <= r.substeps; ++k) frames << ",dye_mse_frame" << k;
  frames << '\n' << std::setprecision(9);
  for (const FluidMethodScores& m : r.methods) {
    frames << m.name;
    for (double v : m.dye_mse_by_frame) frames << ',' << v;
    frames << '\n';
  }
  write_file_atomic(out_dir + "/dye_mse_by_frame.csv", frames.str());
  write_file_atomic(out_dir + "/summary.md", fluid_summary_markdown(r));

  // coarse | models | reference, each enlarged so that a cell is a 4x4 block, 4-pixel gaps.
  const int scale = 4, gap = 4, side = r.grid * scale;
  std::vector<const std::vector<float>*> panels;
  for (const FluidMethodScores& m : r.methods) panels.push_back(&m.picture);
  panels.push_back(&r.reference_picture);
  const int width = int(panels.size()) * (side + gap) - gap;
  std::vector<float> strip(size_t(3) * width * side, 1.0f);
  const size_t cells = size_t(r.grid) * r.grid;
  for (size_t p = 0; p < panels.size(); ++p)
    for (int j = 0; j < 3; ++j)
      for (int y = 0; y < side; ++y)
        for (int x = 0; x < side; ++x)
          strip[(size_t(j) * side + y) * width + p * (side + gap) + x] =
              (*panels[p])[size_t(j) * cells + size_t(y / scale) * r.grid + x / scale];
  write_display_png(out_dir + "/comparison.png", strip.data(), width, side);
}

}  // namespace st
