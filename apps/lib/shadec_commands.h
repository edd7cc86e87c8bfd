// The subcommands of `shadec`; each lives in its own apps/lib/shadec_<name>.cpp.
#pragma once

namespace st {

// argv[0] is the subcommand name; each returns the process exit code.
int shadec_check(int argc, char** argv);
int shadec_info(int argc, char** argv);
int shadec_render(int argc, char** argv);

}  // namespace st
