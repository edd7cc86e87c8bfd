#include "runtime/input_file.h"

#include <filesystem>
#include <stdexcept>
#include <system_error>

namespace st {

void require_input_file(const std::string& path, const char* what, uintmax_t max_bytes) {
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status))
    throw std::runtime_error(path + ": error: cannot open " + what + " file (no such file)");
  if (!std::filesystem::is_regular_file(status))
    throw std::runtime_error(path + ": error: a " + what + " must be a regular file (not a directory or device)");
  const uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw std::runtime_error(path + ": error: cannot read " + what + " file: " + ec.message());
  if (size > max_bytes)
    throw std::runtime_error(path + ": error: " + what + " file of " + std::to_string(size >> 20) +
                             " MiB; at most " + std::to_string(max_bytes >> 20) + " MiB is read");
}

}  // namespace st
