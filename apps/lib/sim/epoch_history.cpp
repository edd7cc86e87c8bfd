#include "apps/lib/sim/epoch_history.h"

#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "apps/lib/image/plot.h"

namespace st {

std::string epoch_history_csv(const std::vector<EpochRecord>& history) {
  std::ostringstream s;
  s << "epoch,train_loss,validation_loss,seconds\n" << std::setprecision(9);
  for (const EpochRecord& e : history)
    s << e.epoch << ',' << e.train_loss << ',' << e.validation_loss << ',' << e.seconds << '\n';
  return s.str();
}

std::vector<EpochRecord> parse_epoch_history(const std::string& csv) {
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

void save_epoch_history_plot(const std::string& path, const std::vector<EpochRecord>& history) {
  LossCurves curves;
  for (const EpochRecord& e : history) {
    curves.train.push_back(e.train_loss);
    curves.validation.push_back(e.validation_loss);
  }
  save_loss_plot(path, curves);
}

}  // namespace st
