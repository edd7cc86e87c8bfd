// Files a user names on the command line or in a settings file are read only when they are
// regular files of a bounded size: a device (/dev/zero), a FIFO or a directory would
// otherwise hang a reader or feed it without end.
#pragma once

#include <cstdint>
#include <string>

namespace st {

// Throws std::runtime_error "PATH: error: ..." naming `what` ("texture", "mesh") unless
// `path` is an existing regular file (links followed) of at most max_bytes.
void require_input_file(const std::string& path, const char* what, uintmax_t max_bytes);

}  // namespace st
