#include "apps/lib/progress.h"

#include <ostream>
#include <unistd.h>

namespace st {

void progress(std::ostream* log, const std::string& text, bool final) {
  if (!log) return;
  static const bool terminal = ::isatty(STDERR_FILENO) != 0;
  if (terminal)
    *log << "\r" << text << (final ? "\n" : "") << std::flush;
  else if (final)
    *log << text << "\n";
}

}  // namespace st
