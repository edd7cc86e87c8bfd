#include "apps/lib/output_paths.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <stdexcept>

#include "apps/lib/cli.h"

namespace st {

namespace fs = std::filesystem;

bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) return fs::equivalent(a, b, ec);
  const fs::path ca = fs::weakly_canonical(a, ec), cb = fs::weakly_canonical(b, ec);
  return !ec && ca == cb;
}

namespace {

bool has_extension(const std::string& path, const std::string& extension) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext == extension;
}

void check_writable(const OutputFile& o) {
  const fs::path p(o.path);
  const fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  const std::string who = o.flag + " '" + o.path + "'";
  if (fs::is_directory(p)) throw std::runtime_error(who + " is a directory");
  if (!fs::is_directory(dir)) throw std::runtime_error(who + ": no such directory");
  if (access(dir.c_str(), W_OK) != 0) throw std::runtime_error(who + ": directory not writable");
  if (fs::exists(p) && access(p.c_str(), W_OK) != 0) throw std::runtime_error(who + ": not writable");
}

}  // namespace

void check_output_files(const std::vector<OutputFile>& outputs, const std::vector<std::string>& inputs) {
  for (size_t i = 0; i < outputs.size(); ++i) {
    const OutputFile& o = outputs[i];
    if (o.path.empty()) continue;
    const std::string who = o.flag + " '" + o.path + "'";
    if (!has_extension(o.path, o.extension))
      throw UsageError(who + ": this output is written as " + o.extension.substr(1) + "; name it *" + o.extension);
    for (const std::string& in : inputs)
      if (!in.empty() && same_file(o.path, in))
        throw UsageError(who + " is an input of this command ('" + in + "'); refusing to overwrite it");
    for (size_t j = 0; j < i; ++j)
      if (!outputs[j].path.empty() && same_file(o.path, outputs[j].path))
        throw UsageError(who + " is also the file of " + outputs[j].flag + "; give each output its own name");
    check_writable(o);
  }
}

}  // namespace st
