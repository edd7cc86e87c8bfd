#include "apps/lib/sim/boids_training.h"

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
#include "apps/lib/sim/boids_model.h"
#include "nn/adam.h"
#include "nn/checkpoint.h"
#include "nn/loss.h"

namespace st {

namespace {

// A batch of examples: input states and targets, flock after flock, and their multipliers.
struct Batch {
  std::vector<float> states, targets;
  std::vector<int> m;
};

Batch random_batch(const BoidsConfig& c, const BoidsTrajectories& train, const StepMultipliers& multipliers,
                   std::mt19937_64& rng) {
  Batch b;
  const size_t flock_size = train.flock_size();
  b.states.resize(size_t(c.batch) * flock_size);
  b.targets.resize(b.states.size());
  for (int i = 0; i < c.batch; ++i) {
    const BoidsSample s = draw_sample(train, multipliers, rng);
    b.m.push_back(s.m);
    gather_sample(train, s, random_boid_order(c.boids, rng), b.states.data() + i * flock_size,
                  b.targets.data() + i * flock_size);
  }
  return b;
}

// Validation: every validation_spacing-th start of every validation flock, each with every
// m of the training range, the loss weighted by P(m).
double validation_loss(BoidsModel& model, const BoidsTrajectories& data, const StepMultipliers& multipliers) {
  const BoidsConfig& c = model.config();
  std::vector<BoidsSample> samples;
  for (int f = 0; f < data.flocks; ++f)
    for (int start = 0; start + multipliers.hi() <= data.steps; start += c.validation_spacing)
      for (int m = multipliers.lo(); m <= multipliers.hi(); ++m) samples.push_back({f, start, m});
  std::vector<int> order(size_t(c.boids));
  for (int b = 0; b < c.boids; ++b) order[size_t(b)] = b;
  const size_t flock_size = data.flock_size();
  double weighted = 0, weights = 0;
  for (size_t first = 0; first < samples.size(); first += size_t(c.batch)) {
    const size_t n = std::min(samples.size() - first, size_t(c.batch));
    Batch b;
    b.states.resize(n * flock_size);
    b.targets.resize(n * flock_size);
    for (size_t i = 0; i < n; ++i) {
      gather_sample(data, samples[first + i], order, b.states.data() + i * flock_size, b.targets.data() + i * flock_size);
      b.m.push_back(samples[first + i].m);
    }
    const Tensor prediction = model.net().forward(model.coarse_step(b.states, b.m).input, false);
    const Tensor target = model.normalise(b.targets, int(n));
    const size_t values = flock_size;
    for (size_t i = 0; i < n; ++i) {
      double sum = 0;
      for (size_t v = 0; v < values; ++v) {
        const double d = double(prediction.data()[i * values + v]) - target.data()[i * values + v];
        sum += d * d;
      }
      const double w = multipliers.probability(b.m[i]);
      weighted += w * sum / double(values);
      weights += w;
    }
  }
  return weights > 0 ? weighted / weights : std::nan("");
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

BoidsTrajectories boids_trajectories(const BoidsConfig& c, const Simulator& simulator, BoidsSplit split,
                                     std::ostream* log) {
  switch (split) {
    case BoidsSplit::Train:
      return simulate_fine_trajectories(simulator, c.train_flocks, c.train_steps, derive_simulation_seed(c.data_seed, 1), log);
    case BoidsSplit::Validation:
      return simulate_fine_trajectories(simulator, c.validation_flocks, c.validation_steps,
                                        derive_simulation_seed(c.data_seed, 2), log);
    case BoidsSplit::Test:
      return simulate_fine_trajectories(simulator, c.test_flocks, c.test_steps, derive_simulation_seed(c.data_seed, 3), log);
  }
  throw std::logic_error("unknown boids split");
}

void train_boids(const BoidsConfig& config, const std::string& out_dir, const TrainRunOptions& options) {
  const ModelDir dir{out_dir};
  std::ostream* log = options.log;
  std::filesystem::create_directories(out_dir);
  const std::string config_text = to_json(config).dump(1) + "\n";
  if (std::filesystem::exists(dir.config())) {
    if (nlohmann::json::parse(read_file(dir.config())) != to_json(config))
      throw std::runtime_error(out_dir + " holds another boids run (its config.json differs); choose another --out");
  } else {
    write_file_atomic(dir.config(), config_text);
  }
  if (config.m_hi > config.train_steps || config.m_hi > config.validation_steps)
    throw std::runtime_error("boids: the trajectories are shorter than the largest step multiplier");

  // A finished run whose last.ckpt was removed (experiments/boids/run.sh keeps best.ckpt
  // only) is not trained again from the start.
  if (!std::filesystem::exists(dir.last()) && std::filesystem::exists(dir.best()) &&
      std::filesystem::exists(dir.log()) && int(parse_epoch_history(read_file(dir.log())).size()) >= config.epochs) {
    if (log) *log << out_dir << ": already trained (" << config.epochs << " epochs)\n";
    return;
  }
  BoidsModel model(config, options.threads);
  if (log) *log << "boids " << config.features << ": " << model.input_channels() << " input channels per boid\n";
  const BoidsTrajectories train = boids_trajectories(config, model.simulator(), BoidsSplit::Train, log);
  const BoidsTrajectories validation = boids_trajectories(config, model.simulator(), BoidsSplit::Validation, log);
  const StepMultipliers multipliers(config.m_lo, config.m_hi, config.m_decay);

  if (std::filesystem::exists(dir.whitening())) {
    model.set_whitening(WhiteningStats::load(dir.whitening()));
  } else {
    std::mt19937_64 rng(derive_simulation_seed(config.seed, 0x5717));
    WhiteningStats stats = model.compute_whitening(train, rng);
    stats.save(dir.whitening());
    model.set_whitening(std::move(stats));
  }

  BoidsNet& net = model.net();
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
      std::mt19937_64 rng(derive_simulation_seed(config.seed, 0xB01D5, uint64_t(step)));
      const Batch b = random_batch(config, train, multipliers, rng);
      const Tensor prediction = net.forward(model.coarse_step(b.states, b.m).input, true);
      const LossResult loss = l2_loss(prediction, model.normalise(b.targets, config.batch));
      net.backward(loss.grad);
      adam.step();
      adam.zero_grad();
      train_sum += loss.value;
      if (options.stop_after_steps >= 0 && step + 1 >= options.stop_after_steps)
        std::_Exit(kStoppedExitCode);  // like a kill: nothing flushed
      if (log && (s + 1) % 10 == 0)
        progress(log, "  epoch " + std::to_string(epoch + 1) + ": step " + std::to_string(s + 1) + "/" +
                          std::to_string(config.steps_per_epoch) + ", loss " + std::to_string(train_sum / (s + 1)),
                 false);
    }
    const double val = validation_loss(model, validation, multipliers);
    history.push_back({epoch + 1, train_sum / config.steps_per_epoch, val, seconds_since(start)});
    const bool improved = val < best;
    best = std::min(best, val);
    const CheckpointMetadata meta = {{"task", "boids"}, {"features", config.features},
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
