// The files a command is asked to write, checked before it does any work: each has the
// extension its format needs, no two name the same file, none is one of the command's inputs
// (also through links: `shadec render x.glsl -o x.glsl` must not replace the shader), and each
// can be written. A refusal costs nothing; a clobbered input or a preview over the EXR costs
// the user's work.
#pragma once

#include <string>
#include <vector>

namespace st {

struct OutputFile {
  std::string flag;       // as the user typed it: "-o", "--png"
  std::string path;       // empty: not requested (skipped)
  std::string extension;  // ".exr", ".png", ".json", ".csv" (compared case-insensitively)
};

// Throws "FLAG 'PATH': ..." for the first problem found: UsageError (apps/lib/cli.h) for a
// name the command line should not give (wrong extension, an input, another output's),
// std::runtime_error for a place that cannot be written.
void check_output_files(const std::vector<OutputFile>& outputs, const std::vector<std::string>& inputs);

// Whether a and b are the same file: the same inode when both exist, else the same path
// once links and relative parts are resolved.
bool same_file(const std::string& a, const std::string& b);

}  // namespace st
