// gallery: looks at and measures the shader suite (issue 6).
//   gallery sheet [--ref-spp 1000] [--out experiments/gallery/contact_sheet.png] ...
//       one row per shader: 1 spp | reference | aux features (up to 4) | simplified 1 spp;
//       prints the time each reference took.
//   gallery table [--repeats 3] ...
//       a Markdown table: trace length raw and after each trace pass, the reference
//       implementation's length (docs/REPRODUCTION.md §8), median 1-spp render time with and
//       without trace, RGBx channel count, simplified / full render-time ratio.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "apps/lib/cli.h"
#include "apps/lib/load_shader.h"
#include "apps/lib/render_request.h"
#include "apps/lib/shader_settings.h"
#include "compiler/passes/pipeline.h"
#include "runtime/camera_sampler.h"
#include "runtime/image_io.h"
#include "runtime/render.h"

namespace st {
namespace {

const std::vector<std::string> kDefaultSuite = {"mandelbrot", "bricks",  "trippy_heart", "mandelbulb",
                                                "gear",       "oceanic", "venice",       "texture_maps"};

struct Options {
  std::string shaders_dir = "shaders";
  std::vector<std::string> shaders = kDefaultSuite;
  std::string split = "test_similar";
  int camera_seed = 1;
  int threads = 0;
  // sheet
  int ref_spp = 1000;
  int scale = 5;  // cells are rendered at image size / scale
  std::string out = "experiments/gallery/contact_sheet.png";
  // table
  int repeats = 3;
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// `scale` > 1 renders the same view at 1/scale of the settings' image size (the cameras'
// rays depend on pixel coordinates relative to the image size only), so a 1-spp cell shows
// 1-spp noise and a reference costs 1/scale^2 of a full-size one.
RenderRequest request_for(const ShaderSettings& s, const Options& o, int spp, int scale = 1) {
  const CameraSample draw = sample_cameras(s.camera, o.split, 1, uint64_t(o.camera_seed)).at(0);
  RenderRequest r = view_request(s.image_width / scale, s.image_height / scale, draw, o.threads);
  r.spp = spp;
  r.sigma = spp > 1 ? s.reference_sigma : s.input_sigma;
  r.trace = false;
  r.jitter_channels = false;
  return r;
}

// ---- contact sheet ----

struct Cell {
  int w = 0, h = 0;
  std::vector<float> rgb;  // 3 planes, display values in [0, 1]
};

// Box-filtered downscale of 3 planes (or of one plane repeated) to a cell.
Cell downscale(const float* r, const float* g, const float* b, int w, int h, int scale) {
  Cell c;
  c.w = w / scale;
  c.h = h / scale;
  c.rgb.assign(size_t(3) * c.w * c.h, 0.0f);
  const float* src[3] = {r, g, b};
  for (int ch = 0; ch < 3; ++ch)
    for (int y = 0; y < c.h; ++y)
      for (int x = 0; x < c.w; ++x) {
        double sum = 0;
        for (int dy = 0; dy < scale; ++dy)
          for (int dx = 0; dx < scale; ++dx) {
            const float v = src[ch][size_t(y * scale + dy) * w + size_t(x * scale + dx)];
            sum += std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : 0.0f;
          }
        c.rgb[(size_t(ch) * c.h + y) * c.w + x] = float(sum / (scale * scale));
      }
  return c;
}

// A scalar feature shown as grey between its 2nd and 98th percentile (finite values).
std::vector<float> normalise_for_display(const float* v, size_t n) {
  std::vector<float> finite;
  for (size_t i = 0; i < n; ++i)
    if (std::isfinite(v[i])) finite.push_back(v[i]);
  std::vector<float> out(n, 0.0f);
  if (finite.empty()) return out;
  std::sort(finite.begin(), finite.end());
  const float lo = finite[finite.size() / 50], hi = finite[finite.size() - 1 - finite.size() / 50];
  for (size_t i = 0; i < n; ++i) out[i] = std::isfinite(v[i]) && hi > lo ? (v[i] - lo) / (hi - lo) : 0.0f;
  return out;
}

// The aux planes of a frame grouped by output (normal.x/y/z -> one RGB cell).
std::vector<Cell> aux_cells(const Frame& f, int scale) {
  std::vector<Cell> cells;
  const size_t n = size_t(f.width) * f.height;
  for (size_t i = 0; i < f.aux_names.size();) {
    const std::string& name = f.aux_names[i];
    const std::string base = name.substr(0, name.find('.'));
    size_t count = 1;
    while (i + count < f.aux_names.size() && f.aux_names[i + count].rfind(base + ".", 0) == 0) ++count;
    if (count == 3) {
      std::vector<float> planes(3 * n);
      const bool signed_vector = base == "normal";  // [-1, 1] -> [0, 1]
      for (size_t c = 0; c < 3; ++c)
        for (size_t k = 0; k < n; ++k) {
          const float v = f.plane(f.aux, i + c)[k];
          planes[c * n + k] = signed_vector ? 0.5f + 0.5f * v : v;
        }
      cells.push_back(downscale(&planes[0], &planes[n], &planes[2 * n], f.width, f.height, scale));
    } else {
      const std::vector<float> grey = normalise_for_display(f.plane(f.aux, i), n);
      cells.push_back(downscale(grey.data(), grey.data(), grey.data(), f.width, f.height, scale));
    }
    i += count;
  }
  return cells;
}

Cell colour_cell(const Frame& f, int scale) {
  return downscale(f.plane(f.color, 0), f.plane(f.color, 1), f.plane(f.color, 2), f.width, f.height, scale);
}

int sheet(const Options& o) {
  constexpr int kAuxColumns = 4, kColumns = 3 + kAuxColumns;
  std::vector<std::vector<Cell>> rows;
  int cell_w = 0, cell_h = 0;
  for (const std::string& name : o.shaders) {
    const ShaderSettings s = load_shader_settings(o.shaders_dir + "/" + name + ".json");
    const Program program = load_shader(s.shader_path).program;
    const Renderer renderer(program, s.scene);
    std::vector<Cell> row(kColumns);

    const Frame one = renderer.render(request_for(s, o, 1, o.scale));
    row[0] = colour_cell(one, 1);
    const auto t0 = std::chrono::steady_clock::now();
    const Frame ref = renderer.render(request_for(s, o, o.ref_spp, o.scale));
    std::printf("reference %-14s %d spp at %dx%d: %.1f s\n", name.c_str(), o.ref_spp, ref.width, ref.height,
                seconds_since(t0));
    std::fflush(stdout);
    row[1] = colour_cell(ref, 1);
    const std::vector<Cell> aux = aux_cells(ref, 1);
    for (size_t i = 0; i < aux.size() && i < size_t(kAuxColumns); ++i) row[2 + i] = aux[i];
    if (!s.simplified_path.empty()) {
      const Program simplified = load_shader(s.simplified_path).program;
      const Renderer simple_renderer(simplified, s.scene);
      row[kColumns - 1] = colour_cell(simple_renderer.render(request_for(s, o, 1, o.scale)), 1);
    }
    cell_w = row[0].w;
    cell_h = row[0].h;
    rows.push_back(std::move(row));
  }

  // Assemble with 2-pixel dark gutters; empty cells (no aux / no simplified) stay dark.
  const int gutter = 2, W = kColumns * (cell_w + gutter) + gutter, H = int(rows.size()) * (cell_h + gutter) + gutter;
  std::vector<float> sheet_planes(size_t(3) * W * H, 0.08f);
  for (size_t r = 0; r < rows.size(); ++r)
    for (int c = 0; c < kColumns; ++c) {
      const Cell& cell = rows[r][size_t(c)];
      if (cell.rgb.empty()) continue;
      const int ox = gutter + c * (cell_w + gutter), oy = gutter + int(r) * (cell_h + gutter);
      for (int ch = 0; ch < 3; ++ch)
        for (int y = 0; y < cell.h; ++y)
          for (int x = 0; x < cell.w; ++x)
            sheet_planes[(size_t(ch) * H + size_t(oy + y)) * W + size_t(ox + x)] =
                cell.rgb[(size_t(ch) * cell.h + y) * cell.w + x];
    }
  std::filesystem::create_directories(std::filesystem::path(o.out).parent_path());
  write_display_png(o.out, sheet_planes.data(), W, H);
  std::printf("wrote %s (%dx%d): columns 1 spp | %d spp reference | aux features | simplified 1 spp\n",
              o.out.c_str(), W, H, o.ref_spp);
  return 0;
}

// ---- table ----

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

double median_render_seconds(const Renderer& renderer, RenderRequest request, int repeats) {
  std::vector<double> times;
  for (int i = 0; i < repeats; ++i) {
    request.seed = uint64_t(i);
    const auto t0 = std::chrono::steady_clock::now();
    const Frame f = renderer.render(request);
    times.push_back(seconds_since(t0));
  }
  return median(times);
}

int table(const Options& o) {
  const std::vector<std::string>& passes = trace_pass_names();
  std::vector<std::string> shown;  // passes that change the length (emulation is off here)
  for (const std::string& p : passes)
    if (p != "order" && p != "emulate") shown.push_back(p);

  std::printf("| shader | raw |");
  for (const std::string& p : shown) std::printf(" %s |", p == "subsample" ? "subsample (uniform:200)" : p.c_str());
  std::printf(" reference L (§1.12) | 1 spp no trace (s) | 1 spp with trace (s) | RGBx channels | simplified / full time |\n");
  std::printf("|---|---:|");
  for (size_t i = 0; i < shown.size(); ++i) std::printf("---:|");
  std::printf("---:|---:|---:|---:|---:|\n");

  for (const std::string& name : o.shaders) {
    const ShaderSettings s = load_shader_settings(o.shaders_dir + "/" + name + ".json");
    std::vector<std::pair<std::string, std::string>> variants = {{name, s.shader_path}};
    if (!s.simplified_path.empty()) variants.push_back({name + " (simplified)", s.simplified_path});
    double full_time = 0;
    for (const auto& [label, path] : variants) {
      const LoadedShader loaded = load_shader(path, TracePipelineOptions{});
      const Program& program = loaded.program;
      const size_t raw = loaded.candidates;
      std::map<std::string, size_t> after;
      for (const PassReport& r : loaded.passes) after[r.pass] = r.trace_length_after;

      const Renderer renderer(program, s.scene);
      RenderRequest request = request_for(s, o, 1);
      const double t_plain = median_render_seconds(renderer, request, o.repeats);
      request.trace = true;
      request.jitter_channels = true;
      const double t_trace = median_render_seconds(renderer, request, o.repeats);
      const bool simplified = path == s.simplified_path;
      if (!simplified) full_time = t_plain;
      const int ref_len = simplified ? s.reference_trace_length_simplified : s.reference_trace_length;

      std::printf("| %s | %zu |", label.c_str(), raw);
      for (const std::string& p : shown) std::printf(" %zu |", after[p]);
      char ratio[32] = "";
      if (simplified) std::snprintf(ratio, sizeof ratio, "%.2f", t_plain / full_time);
      std::printf(" %s | %.2f | %.2f | %d | %s |\n", ref_len ? std::to_string(ref_len).c_str() : "–", t_plain, t_trace,
                  s.rgbx_channels, ratio);
      std::fflush(stdout);
    }
  }
  std::printf("\nRender times: median of %d renders of %s camera-seed %d at the settings' image size, "
              "threads %d (0 = all cores), colour + aux, no file I/O; with trace = the uniform:200 trace "
              "planes + 2 jitter planes.\n",
              o.repeats, o.split.c_str(), o.camera_seed, o.threads);
  return 0;
}

}  // namespace
}  // namespace st

int main(int argc, char** argv) {
  st::Options o;
  CLI::App app{"gallery: contact sheet and measurements of the shader suite"};
  app.require_subcommand(1);
  auto common = [&o](CLI::App* cmd) {
    cmd->add_option("--shaders-dir", o.shaders_dir, "folder of the suite's .json/.glsl");
    cmd->add_option("--shaders", o.shaders, "shader names (default: the whole suite)")->delimiter(',');
    cmd->add_option("--split", o.split, "camera split to draw from");
    cmd->add_option("--camera-seed", o.camera_seed, "camera draw seed");
    cmd->add_option("--threads", o.threads, "worker threads (0: all cores)");
  };
  CLI::App* sheet_cmd = app.add_subcommand("sheet", "render the contact sheet");
  common(sheet_cmd);
  sheet_cmd->add_option("--ref-spp", o.ref_spp, "samples per pixel of the references")->check(CLI::PositiveNumber);
  sheet_cmd->add_option("--scale", o.scale, "cells are rendered at the image size / scale")->check(CLI::Range(1, 64));
  sheet_cmd->add_option("--out", o.out, "output PNG");
  CLI::App* table_cmd = app.add_subcommand("table", "print the Markdown measurement table");
  common(table_cmd);
  table_cmd->add_option("--repeats", o.repeats, "renders per timing (median)")->check(CLI::PositiveNumber);
  if (const auto code = st::parse_command_line(app, argc, argv)) return *code;
  return st::run_command("gallery", [&] { return sheet_cmd->parsed() ? st::sheet(o) : st::table(o); });
}
