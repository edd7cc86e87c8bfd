// What the simulation tasks' training (boids, fluid) shares: the model directory's
// bookkeeping and the epoch loop. A run writes config.json, refuses a directory that holds
// another run, resumes from last.ckpt (weights, Adam and the loss history) and, finished and
// with last.ckpt removed (as the experiments' run.sh leave it), is not trained again. Each
// epoch is steps_per_epoch Adam steps and one validation; the best epoch's weights go to
// best.ckpt, and log.csv and loss.png follow every epoch, each file written atomically.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <random>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "apps/lib/learn/model_dir.h"
#include "apps/lib/learn/training.h"
#include "apps/lib/sim/seeds.h"
#include "nn/layer.h"
#include "runtime/whitening.h"

namespace st {

struct SimulationSchedule {
  std::string task, features;  // in messages and the checkpoints' metadata
  int epochs = 0, steps_per_epoch = 0;
  double learning_rate = 0;
};

// Creates the directory and its config.json, or checks that the one there is `config`
// (std::runtime_error "... holds another <task> run" otherwise). False when the run is finished
// and only its best.ckpt is left: there is nothing to train.
bool begin_simulation_run(const ModelDir& dir, const nlohmann::json& config, const SimulationSchedule& schedule,
                          std::ostream* log);

// The run's input statistics: its whitening.txt, or compute(rng) saved there (rng keyed by the
// run's seed, so that a resumed run computes what an uninterrupted one would).
template <class Compute>
WhiteningStats simulation_whitening(const ModelDir& dir, uint64_t seed, Compute compute) {
  if (std::filesystem::exists(dir.whitening())) return WhiteningStats::load(dir.whitening());
  std::mt19937_64 rng(derive_simulation_seed(seed, 0x5717));
  WhiteningStats stats = compute(rng);
  stats.save(dir.whitening());
  return stats;
}

// The epochs from where last.ckpt left off to schedule.epochs. train_step(step) runs one
// batch's forward and backward on `net` and returns its loss (step counts from 0 over all
// epochs, to key its random draws); validate() returns the validation loss.
void run_simulation_epochs(const SimulationSchedule& schedule, Module& net, const ModelDir& dir,
                           const TrainRunOptions& options, const std::function<double(int64_t)>& train_step,
                           const std::function<double()>& validate);

}  // namespace st
