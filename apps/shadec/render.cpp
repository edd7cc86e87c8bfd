// shadec render: compile a shader, render colour + aux + trace to a multi-channel EXR.
//
// Every user error ends in one line "shadec render: error: ..." (or the compiler's
// diagnostics), exit status 1, and no output file: the EXR and PNG are written to a
// temporary name and renamed, and nothing is written before the render succeeded.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "apps/lib/cli.h"
#include "apps/lib/load_shader.h"
#include "apps/lib/output_paths.h"
#include "apps/lib/shader_settings.h"
#include "apps/lib/trace_sampler.h"
#include "apps/shadec/commands.h"
#include "compiler/passes/pipeline.h"
#include "compiler/passes/subsample.h"
#include "compiler/trace_manifest.h"
#include "runtime/camera_sampler.h"
#include "runtime/exr_io.h"
#include "runtime/image_io.h"
#include "runtime/render.h"

namespace st {

namespace {

namespace fs = std::filesystem;

// The largest image side we accept: far beyond any real use, small enough that sizes
// multiply without overflow.
constexpr int kMaxImageSide = 1 << 16;

struct Options {
  std::string shader, output, png, geometry, settings, trace = "uniform", split = "train";
  std::string camera_pos, camera_angles, fov, compression = "auto";
  std::string fp = std::string(fp_mode_name(CompileOptions{}.fp_mode));
  std::vector<std::string> textures;  // "N=FILE" or "iChannelN=FILE"
  int width = 0, height = 0, spp = 1, frame = 0, threads = 0, margin = 0, trace_target = kDefaultTraceLength;
  uint64_t seed = 0;
  int64_t camera_seed = -1;
  std::optional<float> time, sigma;  // unset: the settings' or the camera draw's
  bool no_trace = false, half = false, emulate_branches = false, no_settings = false;
};

glm::vec3 parse_vec3(const std::string& text, const char* what) {
  glm::vec3 v;
  char c1 = 0, c2 = 0;
  std::istringstream is(text);
  if (!(is >> v.x >> c1 >> v.y >> c2 >> v.z) || c1 != ',' || c2 != ',' || !is.eof() || !std::isfinite(v.x) ||
      !std::isfinite(v.y) || !std::isfinite(v.z))
    throw UsageError(std::string(what) + " '" + text + "': expected three numbers X,Y,Z");
  return v;
}

GeometrySettings parse_geometry(const std::string& text, const fs::path& base) {
  GeometrySettings g;
  if (text == "none") g.kind = GeometryKind::None;
  else if (text == "plane") g.kind = GeometryKind::Plane;
  else if (text == "sphere") g.kind = GeometryKind::Sphere;
  else if (text.rfind("mesh:", 0) == 0 && text.size() > 5) {
    g.kind = GeometryKind::Mesh;
    g.mesh_path = text.substr(5);
    if (!fs::exists(g.mesh_path) && fs::exists(base / g.mesh_path)) g.mesh_path = (base / g.mesh_path).string();
  } else {
    throw UsageError("unknown geometry '" + text + "' (expected none, plane, sphere or mesh:FILE.obj)");
  }
  return g;
}

FovMode parse_fov(const std::string& text, float& degrees) {
  if (text == "small") return FovMode::Small;
  if (text == "regular") return FovMode::Regular;
  if (text == "small_separable") return FovMode::SmallSeparable;
  char* end = nullptr;
  degrees = std::strtof(text.c_str(), &end);
  if (end && *end == 0 && degrees > 0 && degrees < 180) return FovMode::Degrees;
  throw UsageError("unknown field of view '" + text + "' (expected small, regular, small_separable or degrees)");
}

// STRATEGY[:TARGET] (compiler/passes/subsample.h).
void parse_trace_option(const std::string& text, TracePipelineOptions& options) {
  try {
    const int given_target = options.target;
    options.strategy = split_strategy_and_target(text, &options.target);
    if (options.strategy == "full" && options.target != given_target)
      throw UsageError("--trace '" + text + "': full keeps every channel and takes no target");
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--trace: ") + e.what());
  }
}

size_t physical_memory_bytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? size_t(pages) * size_t(page) : 0;
}

std::string gib(double bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f GiB", bytes / double(1ull << 30));
  return buf;
}

// A progress bar on stderr, shown only on a terminal and only once a render has taken
// more than a second (short renders stay silent).
class ProgressBar {
 public:
  ProgressBar() : enabled_(isatty(STDERR_FILENO)), start_(std::chrono::steady_clock::now()) {}
  void update(double fraction) {
    if (!enabled_) return;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    if (elapsed < 1.0) return;
    const int width = 40, filled = int(fraction * width + 0.5);
    std::fprintf(stderr, "\rrender [%s%s] %3d%%  %.1fs", std::string(size_t(filled), '#').c_str(),
                 std::string(size_t(width - filled), ' ').c_str(), int(fraction * 100 + 0.5), elapsed);
    std::fflush(stderr);
    shown_ = true;
  }
  ~ProgressBar() {
    if (shown_) std::fputc('\n', stderr);
  }

 private:
  bool enabled_, shown_ = false;
  std::chrono::steady_clock::time_point start_;
};

int run(const Options& o, const std::vector<std::string>& given) {
  auto was_given = [&](const std::string& flag) { return std::find(given.begin(), given.end(), flag) != given.end(); };
  if (o.output.empty()) throw UsageError("-o needs a file name");
  const std::optional<ExrCompression> chosen_compression =
      o.compression == "auto" ? std::nullopt : parse_exr_compression(o.compression);
  if (o.compression != "auto" && !chosen_compression)
    throw UsageError("--compression '" + o.compression + "': expected auto, none, rle, zips, zip or piz");
  if (!fs::exists(o.shader)) throw std::runtime_error("cannot open shader '" + o.shader + "': no such file");
  if (!fs::is_regular_file(o.shader))
    throw std::runtime_error("shader '" + o.shader + "' is not a regular file (a directory or a device?)");

  // Per-shader settings beside the shader (or named), unless --no-settings.
  std::optional<ShaderSettings> settings;
  const std::string settings_path = !o.settings.empty() ? o.settings : settings_path_for_shader(o.shader);
  if (!o.no_settings && (!o.settings.empty() || fs::exists(settings_path)))
    settings = load_shader_settings(settings_path);

  RenderRequest request;
  request.image_width = o.width > 0 ? o.width : settings ? settings->image_width : 960;
  request.image_height = o.height > 0 ? o.height : settings ? settings->image_height : 640;
  if ((was_given("--width") && o.width <= 0) || (was_given("--height") && o.height <= 0) ||
      request.image_width <= 0 || request.image_height <= 0)
    throw UsageError("image size must be positive");
  if (request.image_width > kMaxImageSide || request.image_height > kMaxImageSide)
    throw UsageError("image size " + std::to_string(request.image_width) + "x" + std::to_string(request.image_height) +
                    " is absurd (at most " + std::to_string(kMaxImageSide) + " per side)");
  if (o.margin < 0 || o.margin > kMaxImageSide) throw UsageError("--margin must be between 0 and 65536");
  request.x0 = request.y0 = -o.margin;
  request.width = request.image_width + 2 * o.margin;
  request.height = request.image_height + 2 * o.margin;
  if (o.spp < 1 || o.spp > 1'000'000) throw UsageError("--spp must be between 1 and 1000000");
  request.spp = o.spp;
  request.trace = !o.no_trace && o.spp == 1;
  if (!o.no_trace && o.spp > 1 && was_given("--trace"))
    throw UsageError("--trace needs --spp 1 (a multi-sample reference has no trace)");
  if (o.sigma && !(*o.sigma >= 0 && *o.sigma <= 100)) throw UsageError("--sigma must be between 0 and 100 pixels");
  if (o.time && !std::isfinite(*o.time)) throw UsageError("--time must be a finite number");
  request.sigma = o.sigma ? *o.sigma : settings ? (o.spp > 1 ? settings->reference_sigma : settings->input_sigma) : 0.3f;
  request.seed = o.seed;
  request.frame = o.frame;
  request.threads = o.threads;
  if (o.threads < 0 || o.threads > 1024) throw UsageError("--threads must be between 0 and 1024");

  // Camera: a draw of the shader's distribution, or explicit, or the default pinhole.
  if (o.camera_seed >= 0) {
    if (!settings) throw UsageError("--camera-seed needs the shader's settings file (" + settings_path + ")");
    if (was_given("--camera-pos") || was_given("--camera-angles"))
      throw UsageError("--camera-seed and --camera-pos/--camera-angles are exclusive");
    std::vector<CameraSample> draw;
    try {
      draw = sample_cameras(settings->camera, o.split, 1, uint64_t(o.camera_seed));
    } catch (const std::exception& e) {
      throw UsageError(std::string("camera sampling: ") + e.what());
    }
    request.camera = draw.at(0).camera;
    request.time = draw[0].time;
  } else if (settings) {
    request.camera.fov_mode = settings->camera.fov;
  }
  if (was_given("--camera-pos")) request.camera.position = parse_vec3(o.camera_pos, "--camera-pos");
  if (was_given("--camera-angles")) request.camera.angles = parse_vec3(o.camera_angles, "--camera-angles");
  if (!o.fov.empty()) request.camera.fov_mode = parse_fov(o.fov, request.camera.fov_degrees);
  if (o.time) request.time = *o.time;

  SceneSettings scene = settings ? settings->scene : SceneSettings{};
  if (!o.geometry.empty()) scene.geometry = parse_geometry(o.geometry, fs::path(o.shader).parent_path());
  for (const std::string& t : o.textures) {
    const size_t eq = t.find('=');
    std::string channel = eq == std::string::npos ? "" : t.substr(0, eq);
    if (channel.rfind("iChannel", 0) == 0) channel = channel.substr(8);
    if (channel.size() != 1 || channel[0] < '0' || channel[0] > '3' || eq + 1 >= t.size())
      throw UsageError("--texture '" + t + "': expected iChannelN=FILE with N in 0..3");
    scene.textures[size_t(channel[0] - '0')] = t.substr(eq + 1);
  }

  std::vector<std::string> inputs = {o.shader};
  if (settings) inputs.push_back(settings_path);
  for (const std::string& t : scene.textures) inputs.push_back(t);
  if (scene.geometry.kind == GeometryKind::Mesh) inputs.push_back(scene.geometry.mesh_path);
  check_output_files({{"-o", o.output, ".exr"}, {"--png", o.png, ".png"}}, inputs);

  ShaderLoadOptions load;
  load.compile.fp_mode = fp_mode_of(o.fp);
  if (request.trace) {
    TracePipelineOptions& trace_options = load.trace.emplace();
    trace_options.target = o.trace_target;
    parse_trace_option(o.trace, trace_options);
    trace_options.emulate_branches = o.emulate_branches;
    if (settings) {  // cluster on this render's scene (--texture and --geometry included)
      ShaderSettings sampled = *settings;
      sampled.scene = scene;
      trace_options.sample_trace = rendered_trace_sampler(sampled);
    }
  }
  const Program program = [&] {
    try {
      return load_shader(o.shader, load).program;
    } catch (const UsageError& e) {
      throw UsageError(std::string("--trace: ") + e.what());
    }
  }();

  const auto renderer = std::make_unique<Renderer>(program, scene);
  // Refuse before allocating: the frame plus a margin for inputs and the executor.
  const size_t needed = renderer->estimated_frame_bytes(request);
  const size_t physical = physical_memory_bytes();
  if (physical && needed > physical / 10 * 8)
    throw std::runtime_error("this render needs about " + gib(double(needed)) + " (" + std::to_string(program.trace.size()) +
                    " trace planes of " + std::to_string(request.width) + "x" + std::to_string(request.height) +
                    ") but the machine has " + gib(double(physical)) +
                    "; use --no-trace, a smaller --trace target or a smaller image");

  ProgressBar bar;
  request.progress = [&bar](double f) { bar.update(f); };
  Frame frame = renderer->render(request);
  request.progress = nullptr;

  const std::vector<TraceChannel> manifest = request.trace ? trace_manifest(program) : std::vector<TraceChannel>{};
  const glm::vec3 p = request.camera.position, a = request.camera.angles;
  char camera[160];
  std::snprintf(camera, sizeof camera, "position %.9g,%.9g,%.9g angles %.9g,%.9g,%.9g", p.x, p.y, p.z, a.x, a.y, a.z);
  std::map<std::string, std::string> attributes = {
      {"shadetrace.shader", o.shader},
      {"shadetrace.seed", std::to_string(request.seed)},
      {"shadetrace.frame", std::to_string(request.frame)},
      {"shadetrace.spp", std::to_string(request.spp)},
      {"shadetrace.sigma", std::to_string(request.sigma)},
      {"shadetrace.time", std::to_string(request.time)},
      {"shadetrace.camera", camera},
      {"shadetrace.window", std::to_string(request.x0) + "," + std::to_string(request.y0) + " " +
                                std::to_string(request.width) + "x" + std::to_string(request.height) + " of " +
                                std::to_string(request.image_width) + "x" + std::to_string(request.image_height)},
  };
  try {
    // auto: the trade-off bench_whole_process finds: PIZ for trace planes (well under ZIP's
    // time, at a size sometimes above and sometimes below ZIP's), none for colour and aux
    // alone (1-sample colour and the jitter planes are noise to a lossless codec, so any
    // codec costs many times the write for a few percent).
    const ExrCompression compression =
        chosen_compression.value_or(manifest.empty() ? ExrCompression::None : ExrCompression::Piz);
    write_exr(o.output, frame, manifest, o.half, attributes, compression);
    if (!o.png.empty()) write_display_png(o.png, frame.color.data(), frame.width, frame.height);
  } catch (const std::exception& e) {
    std::error_code ec;
    if (!o.png.empty()) fs::remove(o.output, ec);  // all or nothing
    throw;
  }
  return 0;
}

}  // namespace

int shadec_render(int argc, char** argv) {
  CLI::App app{"Render a shader to a multi-channel EXR: R G B, aux.<name>, trace.<index>, jitter.n1/n2, "
               "with the trace manifest in the header.",
               "shadec render"};
  Options o;
  app.add_option("shader", o.shader, "shader source (.glsl)")->required();
  app.add_option("-o,--output", o.output, "output EXR")->required();
  app.add_option("--width", o.width, "image width (default: settings, else 960)");
  app.add_option("--height", o.height, "image height (default: settings, else 640)");
  app.add_option("--margin", o.margin, "also evaluate M pixels outside each border");
  app.add_option("--spp", o.spp, "samples per pixel (> 1: streaming mean, no trace)");
  // CLI11 reads "-1" into an unsigned value by wrapping it round.
  const CLI::Validator unsigned_integer(
      [](std::string& text) { return text.empty() || text[0] == '-' ? "must be a non-negative integer" : ""; }, "UINT");
  app.add_option("--seed", o.seed, "jitter seed")->check(unsigned_integer);
  app.add_option("--frame", o.frame, "iFrame, also part of the jitter key");
  app.add_option("--time", o.time, "iTime (default: the --camera-seed draw's, else 0)");
  app.add_option("--sigma", o.sigma, "jitter std dev in pixels (default: settings, else 0.3)");
  app.add_option("--camera-seed", o.camera_seed, "draw the camera and time from the settings' distribution");
  app.add_option("--split", o.split, "distribution split for --camera-seed (train, validation, test_*)");
  app.add_option("--camera-pos", o.camera_pos, "camera position X,Y,Z");
  app.add_option("--camera-angles", o.camera_angles, "Euler angles A1,A2,A3 (radians)");
  app.add_option("--fov", o.fov, "small | regular | small_separable | DEGREES");
  app.add_option("--texture", o.textures, "bind an image: iChannelN=FILE (repeatable; overrides settings)");
  app.add_option("--geometry", o.geometry, "none | plane | sphere | mesh:FILE.obj (default: settings, else none)");
  app.add_option("--settings", o.settings, "settings JSON (default: the shader's .json beside it, if any)");
  app.add_flag("--no-settings", o.no_settings, "ignore the settings file beside the shader");
  app.add_option("--trace", o.trace, "trace strategy STRATEGY[:TARGET]: " + trace_strategy_forms() + " (default uniform)");
  app.add_option("--trace-target", o.trace_target, "target trace length")->capture_default_str();
  app.add_flag("--no-trace", o.no_trace, "write colour and aux only");
  app.add_flag("--emulate-branches", o.emulate_branches, "zero the trace values of branches not taken");
  app.add_flag("--half", o.half, "16-bit float channels");
  app.add_option("--compression", o.compression,
                 "EXR codec: auto (piz with a trace, none without), none, rle, zips, zip, piz");
  app.add_option("--png", o.png, "also write the colour as an 8-bit PNG (display values as they are)");
  app.add_option("--threads", o.threads, "worker threads (0: all cores)");
  add_fp_option(app, o.fp);
  if (const auto code = parse_command_line(app, argc, argv)) return *code;
  std::vector<std::string> given;
  for (const CLI::Option* opt : app.get_options())
    if (opt->count() > 0) given.push_back(opt->get_name());
  return run_command("shadec render", [&] { return run(o, given); });
}

}  // namespace st
