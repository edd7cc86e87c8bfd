#include "apps/lib/progress.h"

#include <chrono>
#include <ostream>
#include <unistd.h>

namespace st {

void progress(std::ostream* log, const std::string& text, bool final) {
  if (!log) return;
  static const bool terminal = ::isatty(STDERR_FILENO) != 0;
  if (terminal) {
    *log << "\r" << text << (final ? "\n" : "") << std::flush;
    return;
  }
  // A log file gets a line now and then, so that long work shows it is moving.
  using Clock = std::chrono::steady_clock;
  static Clock::time_point last_line = Clock::now();
  if (final || Clock::now() - last_line >= std::chrono::seconds(30)) {
    *log << text << std::endl;
    last_line = Clock::now();
  }
}

}  // namespace st
