#include "apps/lib/sim/fluid_training.h"

#include <cmath>
#include <filesystem>
#include <ostream>

#include <nlohmann/json.hpp>

#include "apps/lib/sim/fluid_model.h"
#include "apps/lib/sim/simulation_training.h"

namespace st {

namespace {

double validation_loss(FluidModel& model, const FluidSequences& data) {
  const FluidConfig& c = model.config();
  const std::vector<FluidSample> samples = spaced_fluid_samples(data, c.substeps, c.validation_spacing);
  double sum = 0;
  for (size_t first = 0; first < samples.size(); first += size_t(c.batch)) {
    const std::vector<FluidSample> batch(samples.begin() + long(first),
                                         samples.begin() + long(std::min(samples.size(), first + size_t(c.batch))));
    const FluidLoss loss = fluid_loss(model.predict(model.coarse_step(data, batch)), model.target(data, batch), c.substeps,
                                      c.dye_weight);
    sum += loss.value * double(batch.size());
  }
  return samples.empty() ? std::nan("") : sum / double(samples.size());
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
  const SimulationSchedule schedule{"fluid", config.features, config.epochs, config.steps_per_epoch,
                                    config.learning_rate};
  if (!begin_simulation_run(dir, to_json(config), schedule, log)) return;
  for (int frames : {config.train_frames, config.validation_frames})
    if (frames <= config.substeps) throw std::runtime_error("fluid: the sequences are shorter than a coarse step");
  FluidModel model(config, options.threads);
  if (log) *log << "fluid " << config.features << ": " << model.input_channels() << " input channels per cell\n";
  const FluidSequences train = fluid_sequences(config, model.simulator(), FluidSplit::Train, log);
  const FluidSequences validation = fluid_sequences(config, model.simulator(), FluidSplit::Validation, log);

  model.set_whitening(
      simulation_whitening(dir, config.seed, [&](std::mt19937_64& rng) { return model.compute_whitening(train, rng); }));

  DenoiseNet& net = model.net();
  run_simulation_epochs(
      schedule, net, dir, options,
      [&](int64_t step) {
        std::mt19937_64 rng(derive_simulation_seed(config.seed, 0xF1D, uint64_t(step)));
        std::vector<FluidSample> batch;
        for (int i = 0; i < config.batch; ++i) batch.push_back(draw_fluid_sample(train, config.substeps, rng));
        const FluidModel::Step coarse = model.coarse_step(train, batch);
        Tensor prediction = net.forward(coarse.input);
        for (size_t i = 0; i < prediction.size(); ++i) prediction.data()[i] += coarse.base.data()[i];
        const FluidLoss loss = fluid_loss(prediction, model.target(train, batch), config.substeps, config.dye_weight);
        net.backward(loss.grad);
        return loss.value;
      },
      [&] { return validation_loss(model, validation); });
}

}  // namespace st
