// Progress lines on stderr: redrawn in place on a terminal, and only the final line of each
// stage in a log file (so logs stay readable).
#pragma once

#include <iosfwd>
#include <string>

namespace st {

// `final`: the stage is complete (always printed, ends the line).
void progress(std::ostream* log, const std::string& text, bool final);

}  // namespace st
