#include "apps/lib/sim/simulation_training.h"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <nlohmann/json.hpp>

#include "apps/lib/atomic_file.h"
#include "apps/lib/image/plot.h"
#include "apps/lib/progress.h"
#include "nn/adam.h"
#include "nn/checkpoint.h"

namespace st {

namespace {

struct EpochRecord {
  int epoch = 0;
  double train_loss = 0, validation_loss = 0, seconds = 0;
};

std::string history_csv(const std::vector<EpochRecord>& history) {
  std::ostringstream s;
  s << "epoch,train_loss,validation_loss,seconds\n" << std::setprecision(9);
  for (const EpochRecord& e : history)
    s << e.epoch << ',' << e.train_loss << ',' << e.validation_loss << ',' << e.seconds << '\n';
  return s.str();
}

std::vector<EpochRecord> parse_history(const std::string& csv) {
  std::vector<EpochRecord> history;
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    EpochRecord e;
    char c1, c2, c3;
    std::istringstream row(line);
    if (!(row >> e.epoch >> c1 >> e.train_loss >> c2 >> e.validation_loss >> c3 >> e.seconds))
      throw std::runtime_error("corrupt loss history in the checkpoint");
    history.push_back(e);
  }
  return history;
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

bool begin_simulation_run(const ModelDir& dir, const nlohmann::json& config, const SimulationSchedule& schedule,
                          std::ostream* log) {
  std::filesystem::create_directories(dir.path);
  if (std::filesystem::exists(dir.config())) {
    if (nlohmann::json::parse(read_file(dir.config())) != config)
      throw std::runtime_error(dir.path + " holds another " + schedule.task +
                               " run (its config.json differs); choose another --out");
  } else {
    write_file_atomic(dir.config(), config.dump(1) + "\n");
  }
  if (!std::filesystem::exists(dir.last()) && std::filesystem::exists(dir.best()) &&
      std::filesystem::exists(dir.log()) && int(parse_history(read_file(dir.log())).size()) >= schedule.epochs) {
    if (log) *log << dir.path << ": already trained (" << schedule.epochs << " epochs)\n";
    return false;
  }
  return true;
}

void run_simulation_epochs(const SimulationSchedule& schedule, Module& net, const ModelDir& dir,
                           const TrainRunOptions& options, const std::function<double(int64_t)>& train_step,
                           const std::function<double()>& validate) {
  std::ostream* log = options.log;
  AdamOptions adam_options;
  adam_options.learning_rate = schedule.learning_rate;
  Adam adam(net.parameters(), adam_options);
  std::vector<EpochRecord> history;
  double best = INFINITY;
  if (std::filesystem::exists(dir.last())) {
    const CheckpointMetadata meta = load_checkpoint(dir.last(), net, &adam);
    history = parse_history(meta.at("history"));
    for (const EpochRecord& e : history) best = std::min(best, e.validation_loss);
    if (log) *log << "resuming after epoch " << history.size() << "\n";
  }
  for (int epoch = int(history.size()); epoch < schedule.epochs; ++epoch) {
    const auto start = std::chrono::steady_clock::now();
    double train_sum = 0;
    for (int s = 0; s < schedule.steps_per_epoch; ++s) {
      const int64_t step = int64_t(epoch) * schedule.steps_per_epoch + s;
      train_sum += train_step(step);
      adam.step();
      adam.zero_grad();
      if (options.stop_after_steps >= 0 && step + 1 >= options.stop_after_steps)
        std::_Exit(kStoppedExitCode);  // like a kill: nothing flushed
      if (log && (s + 1) % 10 == 0)
        progress(log, "  epoch " + std::to_string(epoch + 1) + ": step " + std::to_string(s + 1) + "/" +
                          std::to_string(schedule.steps_per_epoch) + ", loss " + std::to_string(train_sum / (s + 1)),
                 false);
    }
    const double val = validate();
    history.push_back({epoch + 1, train_sum / schedule.steps_per_epoch, val, seconds_since(start)});
    const bool improved = val < best;
    best = std::min(best, val);
    const CheckpointMetadata meta = {{"task", schedule.task}, {"features", schedule.features},
                                     {"epoch", std::to_string(epoch + 1)}, {"history", history_csv(history)}};
    if (improved) save_checkpoint(dir.best(), net, nullptr, meta);
    save_checkpoint(dir.last(), net, &adam, meta);
    write_file_atomic(dir.log(), history_csv(history));
    LossCurves curves;
    for (const EpochRecord& e : history) {
      curves.train.push_back(e.train_loss);
      curves.validation.push_back(e.validation_loss);
    }
    save_loss_plot(dir.loss_plot(), curves);
    if (log) {
      std::ostringstream line;
      line << "epoch " << epoch + 1 << "/" << schedule.epochs << ": train " << history.back().train_loss
           << ", validation " << val << (improved ? " (best)" : "") << ", " << std::fixed << std::setprecision(1)
           << history.back().seconds << " s";
      progress(log, line.str(), true);
    }
  }
}

}  // namespace st
