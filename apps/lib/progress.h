// Progress lines on stderr: redrawn in place on a terminal; in a log file the final line of
// each stage and at most one line every 30 seconds (so logs stay readable and long stages
// still show they are moving).
#pragma once

#include <iosfwd>
#include <string>

namespace st {

// `final`: the stage is complete (always printed, ends the line).
void progress(std::ostream* log, const std::string& text, bool final);

}  // namespace st
