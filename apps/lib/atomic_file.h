// Whole-file writes that never leave a half-written file at the destination: the text goes
// to a temporary file in the same folder, which is then renamed over the target.
#pragma once

#include <string>

namespace st {

// Throws std::runtime_error naming the path on failure (the temporary file is removed).
void write_file_atomic(const std::string& path, const std::string& contents);
// Throws std::runtime_error naming the path when it cannot be read.
std::string read_file(const std::string& path);

}  // namespace st
