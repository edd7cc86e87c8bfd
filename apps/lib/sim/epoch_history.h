// The loss history of a simulation model's training (boids, fluid): one row per epoch, kept in
// its checkpoints' metadata and as log.csv, so that a resumed run goes on with it.
#pragma once

#include <string>
#include <vector>

namespace st {

struct EpochRecord {
  int epoch = 0;
  double train_loss = 0, validation_loss = 0, seconds = 0;
};

std::string epoch_history_csv(const std::vector<EpochRecord>& history);
// Throws std::runtime_error for a corrupt history.
std::vector<EpochRecord> parse_epoch_history(const std::string& csv);
// The loss curves (apps/lib/image/plot.h) of the history, to `path`.
void save_epoch_history_plot(const std::string& path, const std::vector<EpochRecord>& history);

}  // namespace st
