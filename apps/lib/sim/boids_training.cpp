#include "apps/lib/sim/boids_training.h"

#include <cmath>
#include <filesystem>
#include <ostream>

#include <nlohmann/json.hpp>

#include "apps/lib/learn/model_dir.h"
#include "apps/lib/sim/boids_model.h"
#include "apps/lib/sim/simulation_training.h"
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
  const SimulationSchedule schedule{"boids", config.features, config.epochs, config.steps_per_epoch,
                                    config.learning_rate};
  if (!begin_simulation_run(dir, to_json(config), schedule, log)) return;
  if (config.m_hi > config.train_steps || config.m_hi > config.validation_steps)
    throw std::runtime_error("boids: the trajectories are shorter than the largest step multiplier");
  BoidsModel model(config, options.threads);
  if (log) *log << "boids " << config.features << ": " << model.input_channels() << " input channels per boid\n";
  const BoidsTrajectories train = boids_trajectories(config, model.simulator(), BoidsSplit::Train, log);
  const BoidsTrajectories validation = boids_trajectories(config, model.simulator(), BoidsSplit::Validation, log);
  const StepMultipliers multipliers(config.m_lo, config.m_hi, config.m_decay);

  model.set_whitening(
      simulation_whitening(dir, config.seed, [&](std::mt19937_64& rng) { return model.compute_whitening(train, rng); }));

  BoidsNet& net = model.net();
  run_simulation_epochs(
      schedule, net, dir, options,
      [&](int64_t step) {
        std::mt19937_64 rng(derive_simulation_seed(config.seed, 0xB01D5, uint64_t(step)));
        const Batch b = random_batch(config, train, multipliers, rng);
        const Tensor prediction = net.forward(model.coarse_step(b.states, b.m).input, true);
        const LossResult loss = l2_loss(prediction, model.normalise(b.targets, config.batch));
        net.backward(loss.grad);
        return loss.value;
      },
      [&] { return validation_loss(model, validation, multipliers); });
}

}  // namespace st
