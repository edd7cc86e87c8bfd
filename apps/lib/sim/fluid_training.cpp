#include "apps/lib/sim/fluid_training.h"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <ostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "apps/lib/atomic_file.h"
#include "apps/lib/learn/model_dir.h"
#include "apps/lib/progress.h"
#include "apps/lib/sim/epoch_history.h"
#include "apps/lib/sim/fluid_model.h"
#include "nn/adam.h"
#include "nn/checkpoint.h"

namespace st {

namespace {

double validation_loss(FluidModel& model, const FluidSequences& data) {
  const FluidConfig& c = model.config();
  const std::vector<FluidSample> samples = spaced_fluid_samples(data, c.substeps, c.validation_spacing);
  double sum = 0;
  for (size_t first = 0; first < samples.size(); first += size_t(c.batch)) {
    const std::vector<FluidSample> batch(samples.begin() + long(first),
                                         samples.begin() + long(std::min(samples.size(), first + size_t(c.batch))));
    const FluidLoss loss = fluid_loss(model.predict(model.coarse_step(data, batch)), model.target(data, batch), c.substeps);
    sum += loss.value * double(batch.size());
  }
  return samples.empty() ? std::nan("") : sum / double(samples.size());
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

FluidSequences fluid_sequences(const FluidConfig& c, const Simulator& simulator, FluidSplit split, std::ostream* log) {
  switch (split) {
    case FluidSplit::Train:
      return simulate_fluid(simulator, c.grid, c.train_sequences, c.warmup_frames, c.train_frames,
                            derive_simulation_seed(c.data_seed, 0xF1, 1), log);
    case FluidSplit::Validation:
      return simulate_fluid(simulator, c.grid, c.validation_sequences, c.warmup_frames, c.validation_frames,
                            derive_simulation_seed(c.data_seed, 0xF1, 2), log);
    case FluidSplit::Test:
      return simulate_fluid(simulator, c.grid, c.test_sequences, c.warmup_frames, c.test_frames,
                            derive_simulation_seed(c.data_seed, 0xF1, 3), log);
  }
  throw std::logic_error("unknown fluid split");
}

void train_fluid(const FluidConfig& config, const std::string& out_dir, const TrainRunOptions& options) {
  const ModelDir dir{out_dir};
  std::ostream* log = options.log;
  std::filesystem::create_directories(out_dir);
  if (std::filesystem::exists(dir.config())) {
    if (nlohmann::json::parse(read_file(dir.config())) != to_json(config))
      throw std::runtime_error(out_dir + " holds another fluid run (its config.json differs); choose another --out");
  } else {
    write_file_atomic(dir.config(), to_json(config).dump(1) + "\n");
  }
  for (int frames : {config.train_frames, config.validation_frames})
    if (frames <= config.substeps) throw std::runtime_error("fluid: the sequences are shorter than a coarse step");
  if (!std::filesystem::exists(dir.last()) && std::filesystem::exists(dir.best()) &&
      std::filesystem::exists(dir.log()) && int(parse_epoch_history(read_file(dir.log())).size()) >= config.epochs) {
    if (log) *log << out_dir << ": already trained (" << config.epochs << " epochs)\n";
    return;
  }
  FluidModel model(config, options.threads);
  if (log) *log << "fluid " << config.features << ": " << model.input_channels() << " input channels per cell\n";
  const FluidSequences train = fluid_sequences(config, model.simulator(), FluidSplit::Train, log);
  const FluidSequences validation = fluid_sequences(config, model.simulator(), FluidSplit::Validation, log);

  if (std::filesystem::exists(dir.whitening())) {
    model.set_whitening(WhiteningStats::load(dir.whitening()));
  } else {
    std::mt19937_64 rng(derive_simulation_seed(config.seed, 0x5717));
    WhiteningStats stats = model.compute_whitening(train, rng);
    stats.save(dir.whitening());
    model.set_whitening(std::move(stats));
  }

  DenoiseNet& net = model.net();
  AdamOptions adam_options;
  adam_options.learning_rate = config.learning_rate;
  Adam adam(net.parameters(), adam_options);
  std::vector<EpochRecord> history;
  double best = INFINITY;
  if (std::filesystem::exists(dir.last())) {
    const CheckpointMetadata meta = load_checkpoint(dir.last(), net, &adam);
    history = parse_epoch_history(meta.at("history"));
    for (const EpochRecord& e : history) best = std::min(best, e.validation_loss);
    if (log) *log << "resuming after epoch " << history.size() << "\n";
  }

  for (int epoch = int(history.size()); epoch < config.epochs; ++epoch) {
    const auto start = std::chrono::steady_clock::now();
    double train_sum = 0;
    for (int s = 0; s < config.steps_per_epoch; ++s) {
      const int64_t step = int64_t(epoch) * config.steps_per_epoch + s;
      std::mt19937_64 rng(derive_simulation_seed(config.seed, 0xF1D, uint64_t(step)));
      std::vector<FluidSample> batch;
      for (int i = 0; i < config.batch; ++i) batch.push_back(draw_fluid_sample(train, config.substeps, rng));
      const FluidModel::Step coarse = model.coarse_step(train, batch);
      Tensor prediction = net.forward(coarse.input);
      for (size_t i = 0; i < prediction.size(); ++i) prediction.data()[i] += coarse.base.data()[i];
      const FluidLoss loss = fluid_loss(prediction, model.target(train, batch), config.substeps);
      net.backward(loss.grad);
      adam.step();
      adam.zero_grad();
      train_sum += loss.value;
      if (options.stop_after_steps >= 0 && step + 1 >= options.stop_after_steps)
        std::_Exit(kStoppedExitCode);  // like a kill: nothing flushed
      if (log && (s + 1) % 5 == 0)
        progress(log, "  epoch " + std::to_string(epoch + 1) + ": step " + std::to_string(s + 1) + "/" +
                          std::to_string(config.steps_per_epoch) + ", loss " + std::to_string(train_sum / (s + 1)),
                 false);
    }
    const double val = validation_loss(model, validation);
    history.push_back({epoch + 1, train_sum / config.steps_per_epoch, val, seconds_since(start)});
    const bool improved = val < best;
    best = std::min(best, val);
    const CheckpointMetadata meta = {{"task", "fluid"}, {"features", config.features},
                                     {"epoch", std::to_string(epoch + 1)}, {"history", epoch_history_csv(history)}};
    if (improved) save_checkpoint(dir.best(), net, nullptr, meta);
    save_checkpoint(dir.last(), net, &adam, meta);
    write_file_atomic(dir.log(), epoch_history_csv(history));
    save_epoch_history_plot(dir.loss_plot(), history);
    if (log) {
      std::ostringstream line;
      line << "epoch " << epoch + 1 << "/" << config.epochs << ": train " << history.back().train_loss << ", validation "
           << val << (improved ? " (best)" : "") << ", " << std::fixed << std::setprecision(1) << history.back().seconds
           << " s";
      progress(log, line.str(), true);
    }
  }
}

}  // namespace st
