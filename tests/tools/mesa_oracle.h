// Driving mesa_render from tests and benchmarks: run it on a shader with one Gallium
// driver, read its float32 RGBA result back, and compare images by the conformance
// measure (the share of pixels within a tolerance of a reference in every channel).
// Header-only: test binaries are globbed from *_test.cpp files, so this cannot be a .cpp.
#pragma once

#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <vector>

#include "runtime/render.h"

namespace st::tools {

// Which pixel centres of an image_width x image_height image are evaluated: a grid of
// columns x rows samples, sample (i, j) at fragCoord
//   (x0 + i * stride_x + 0.5, y0 + j * stride_y + 0.5)   (y up, as gl_FragCoord).
struct MesaSampling {
  int columns = 32, rows = 32;
  int image_width = 960, image_height = 640;
  int x0 = 0, y0 = 0;
  int stride_x = 30, stride_y = 20;
  float time = 0;
  int frame = 0;

  std::array<float, 2> frag_coord(int i, int j) const {
    return {float(x0 + i * stride_x) + 0.5f, float(y0 + j * stride_y) + 0.5f};
  }
  size_t count() const { return size_t(columns) * size_t(rows); }
};

struct MesaResult {
  enum class Status { Ok, NoContext, Failed } status = Status::Failed;
  std::vector<float> rgba;  // count() pixels, RGBA interleaved, sample (i, j) at j*columns + i
  std::string log;          // mesa_render's stdout and stderr
  double median_ms = -1;    // with repeat > 0
};

inline std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// Runs `binary` (mesa_render) with GALLIUM_DRIVER=driver. threads > 0 sets LP_NUM_THREADS
// (llvmpipe's rasteriser threads); repeat > 0 also times that many renders. textures[N],
// when not empty, is bound as iChannelN (an 8-bit PNG).
inline MesaResult run_mesa_render(const std::string& binary, const std::string& shader,
                                  const std::string& driver, const MesaSampling& s,
                                  int repeat = 0, int threads = 0,
                                  const std::array<std::string, 4>& textures = {}) {
  MesaResult result;
  if (!std::filesystem::exists(binary)) {
    result.status = MesaResult::Status::NoContext;
    result.log = "mesa_render is not built (" + binary + "): OSMesa was not found at configure time";
    return result;
  }
  static std::atomic<int> counter{0};
  std::filesystem::path out = std::filesystem::temp_directory_path() /
      ("shadetrace_mesa_" + std::to_string(getpid()) + "_" + std::to_string(counter++) + ".raw");
  std::ostringstream cmd;
  cmd << std::setprecision(9);  // iTime round-trips exactly
  cmd << "GALLIUM_DRIVER=" << shell_quote(driver) << ' ';
  if (threads > 0) cmd << "LP_NUM_THREADS=" << threads << ' ';
  cmd << shell_quote(binary) << ' ' << shell_quote(shader) << " --width " << s.columns
      << " --height " << s.rows << " --image-width " << s.image_width << " --image-height "
      << s.image_height << " --x0 " << s.x0 << " --y0 " << s.y0 << " --stride-x " << s.stride_x
      << " --stride-y " << s.stride_y << " --time " << s.time << " --frame " << s.frame
      << " --out " << shell_quote(out.string());
  if (repeat > 0) cmd << " --repeat " << repeat;
  for (size_t n = 0; n < textures.size(); ++n)
    if (!textures[n].empty()) cmd << " --texture " << shell_quote(std::to_string(n) + "=" + textures[n]);
  cmd << " 2>&1";
  FILE* pipe = popen(cmd.str().c_str(), "r");
  if (!pipe) {
    result.log = "cannot run " + binary;
    return result;
  }
  char buffer[4096];
  while (size_t n = fread(buffer, 1, sizeof buffer, pipe)) result.log.append(buffer, n);
  int status = pclose(pipe);
  int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (code == 3) {
    result.status = MesaResult::Status::NoContext;
    return result;
  }
  if (code != 0) return result;
  size_t at = result.log.find("median_ms ");
  if (at != std::string::npos) result.median_ms = std::atof(result.log.c_str() + at + 10);
  result.rgba.resize(s.count() * 4);
  std::ifstream in(out, std::ios::binary);
  in.read(reinterpret_cast<char*>(result.rgba.data()),
          static_cast<std::streamsize>(result.rgba.size() * sizeof(float)));
  bool complete = bool(in);
  in.close();
  std::filesystem::remove(out);
  if (!complete) {
    result.log += "\nmesa_render output is short or missing";
    return result;
  }
  result.status = MesaResult::Status::Ok;
  return result;
}

// Two channel values agree when both are NaN, both are the same infinity, or they differ
// by at most `tolerance`.
inline bool channel_agrees(float a, float b, float tolerance) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  if (std::isinf(a) || std::isinf(b)) return a == b;
  return std::fabs(a - b) <= tolerance;
}

// Share of the `pixels` RGBA-interleaved pixels of `a` that agree with `b` in every one of
// the first `channels` channels (4: RGBA, 3: RGB only).
inline double share_within(const float* a, const float* b, size_t pixels, float tolerance,
                           int channels = 4) {
  if (pixels == 0) return 0.0;
  size_t agreeing = 0;
  for (size_t p = 0; p < pixels; ++p) {
    bool all = true;
    for (int c = 0; c < channels; ++c)
      all = all && channel_agrees(a[p * 4 + c], b[p * 4 + c], tolerance);
    agreeing += all;
  }
  return double(agreeing) / double(pixels);
}

// Conformance shaders state in a comment near the top "Sine-based hash: yes|no" (any
// case). Returns 1 for yes, 0 for no, -1 when the marker is missing.
inline int declares_sine_hash(const std::string& shader_path) {
  std::ifstream in(shader_path);
  std::string line;
  for (int n = 0; n < 20 && std::getline(in, line); ++n) {
    std::string lower = line;
    std::transform(lower.begin(), lower.end(), lower.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    size_t at = lower.find("sine-based hash:");
    if (at == std::string::npos) continue;
    std::string rest = lower.substr(at + 16);
    rest.erase(0, rest.find_first_not_of(" \t"));
    if (rest.rfind("yes", 0) == 0) return 1;
    if (rest.rfind("no", 0) == 0) return 0;
  }
  return -1;
}

// Frame colour (3 planes, row 0 at the top) in mesa_render's layout (RGBA interleaved, row 0
// at the bottom); alpha, which Frame does not carry, is left 1.
inline std::vector<float> to_mesa_layout(const Frame& frame) {
  const size_t w = size_t(frame.width), h = size_t(frame.height);
  std::vector<float> rgba(w * h * 4, 1.0f);
  for (size_t y = 0; y < h; ++y)
    for (size_t x = 0; x < w; ++x)
      for (size_t c = 0; c < 3; ++c) rgba[((h - 1 - y) * w + x) * 4 + c] = frame.plane(frame.color, c)[y * w + x];
  return rgba;
}

// The samples of a full-frame RGBA image in mesa layout, `width` pixels wide, at the grid's
// pixel centres.
inline std::vector<float> subsample(const std::vector<float>& full, int width, const MesaSampling& grid) {
  std::vector<float> out(grid.count() * 4);
  for (int j = 0; j < grid.rows; ++j)
    for (int i = 0; i < grid.columns; ++i)
      for (int c = 0; c < 4; ++c)
        out[(size_t(j) * size_t(grid.columns) + size_t(i)) * 4 + size_t(c)] =
            full[(size_t(grid.y0 + j * grid.stride_y) * size_t(width) + size_t(grid.x0 + i * grid.stride_x)) * 4 +
                 size_t(c)];
  return out;
}

}  // namespace st::tools
