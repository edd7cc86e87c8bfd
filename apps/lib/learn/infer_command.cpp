#include "apps/lib/learn/infer_command.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <vector>

#include <nlohmann/json.hpp>

#include "apps/lib/atomic_file.h"
#include "apps/lib/cli.h"
#include "apps/lib/learn/dataset.h"
#include "apps/lib/learn/evaluation.h"
#include "apps/lib/learn/importance_command.h"
#include "apps/lib/learn/model_dir.h"
#include "apps/lib/learn/reference_cache.h"
#include "apps/lib/learn/temporal.h"
#include "apps/lib/sim/boids_evaluation.h"
#include "apps/lib/sim/fluid_evaluation.h"
#include "apps/lib/output_paths.h"
#include "nn/conv_kernel_bf16.h"
#include "runtime/exr_io.h"
#include "runtime/image_io.h"

namespace st {
namespace {

Frame colour_frame(const std::vector<float>& colour, int w, int h) {
  Frame f;
  f.width = w;
  f.height = h;
  f.color = colour;
  return f;
}

// Horizontal strip of equally sized planar RGB images.
std::vector<float> side_by_side(const std::vector<const std::vector<float>*>& images, int w, int h) {
  const int n = int(images.size()), W = w * n;
  std::vector<float> out(size_t(3) * W * h);
  for (int k = 0; k < n; ++k)
    for (int c = 0; c < 3; ++c)
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          out[size_t(c) * W * h + size_t(y) * W + k * w + x] = (*images[k])[size_t(c) * w * h + size_t(y) * w + x];
  return out;
}

void print_errors(const char* name, const ImageErrors& e, const std::string& extra = "") {
  std::printf("  %-22s PSNR %6.2f dB  SSIM %.4f  FLIP %.4f%s\n", name, e.psnr, e.ssim, e.flip, extra.c_str());
}

nlohmann::json errors_json(const ImageErrors& e) {
  return {{"psnr", e.psnr}, {"ssim", e.ssim}, {"flip", e.flip}, {"mse", e.mse}};
}

void refuse_before_work(const InferOptions& o) {
  if (o.camera_seed < 0 && o.test_set.empty()) throw UsageError("give --camera-seed N or --test-set similar|closer|farther");
  if (o.out.empty()) throw UsageError("-o FILE.exr is required (or --importance FILE.txt to score the trace channels)");
  const bool has_reference = !o.ref.empty() || !o.ref_cache.empty();
  if (!o.side_png.empty() && (o.baseline.empty() || !has_reference))
    throw UsageError("--side-by-side needs --baseline and a reference (--ref or --ref-cache)");
  if (!o.metrics_csv.empty() && !has_reference) throw UsageError("--metrics-csv needs a reference (--ref or --ref-cache)");
  if (o.frames > 0 && (!o.ref.empty() || !o.side_png.empty() || !o.metrics_csv.empty()))
    throw UsageError("--frames scores against --ref-cache (a reference per frame) and writes --metrics-json; "
                     "--ref, --side-by-side and --metrics-csv are for one image");
  // The model's files are inputs too: infer never writes into the model.
  std::vector<std::string> inputs = {o.shader, o.ref, o.baseline};
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(o.model, ec)) inputs.push_back(entry.path().string());
  check_output_files({{"-o", o.out, ".exr"},
                      {"--png", o.png, ".png"},
                      {"--side-by-side", o.side_png, ".png"},
                      {"--metrics-json", o.metrics_json, ".json"},
                      {"--metrics-csv", o.metrics_csv, ".csv"},
                      {"--animation", o.animation, ".gif"}},
                     inputs);
}

// The view to denoise and its number in the seeds of the test inputs and references.
struct TestView {
  CameraSample view;
  uint64_t id = 0;
};

TestView choose_view(const LoadedDenoiser& denoiser, const InferOptions& o) {
  if (o.camera_seed >= 0) return {denoiser.scene().views("test_similar", 1, uint64_t(o.camera_seed))[0], uint64_t(o.camera_seed)};
  const auto views = test_views(denoiser.scene(), denoiser.config(), o.test_set);
  if (o.index >= int(views.size()))
    throw std::runtime_error("--index " + std::to_string(o.index) + ": the " + o.test_set + " test set has " +
                             std::to_string(views.size()) + " images");
  return {views[size_t(o.index)], test_view_id(o.test_set, o.index)};
}

// The test reference of the view, rendered at the model's test sample count (or the
// settings' reference count) into the cache, or read back from it.
std::vector<float> cached_reference(const LoadedDenoiser& denoiser, const TestView& t, const InferOptions& o) {
  const ReferenceKey key = test_reference_key(denoiser, t.view, t.id);
  bool rendered = false;
  std::vector<float> reference = ReferenceCache(o.ref_cache).get(key, denoiser.scene().reference_renderer(), o.threads, &rendered);
  std::printf("  reference: %d spp (%s)\n", key.spp, rendered ? "rendered" : "cached");
  return reference;
}

// Ours, the 1-spp input and (unless switched off) equal-time supersampling against the reference.
void score(const LoadedDenoiser& denoiser, const TestView& t, const LoadedDenoiser::Result& result,
           const std::vector<float>& reference, const InferOptions& o, nlohmann::json& report) {
  const DenoiseScene& scene = denoiser.scene();
  const ImageWindow& window = denoiser.window();
  const int W = window.width, H = window.height;
  // A post-processing task's baselines are post-processed as its target is.
  const ImageErrors ours = image_errors(reference, result.output, W, H);
  const ImageErrors input = image_errors(reference, denoiser.target(result.input_colour, result.condition), W, H);
  print_errors("denoised", ours);
  print_errors("1 spp input", input);
  report["ours"] = errors_json(ours);
  report["input"] = errors_json(input);
  // Pixels whose ray misses the geometry see 0 in every hit field: a kind of input apart.
  const std::vector<float> hits = scene.renderer->pixel_hits(scene.request(t.view, o.threads, window));
  if (!hits.empty()) {
    const HitSplitErrors split = hit_split_errors(reference, result.output, hits, W, H);
    std::printf("  MSE where the rays hit the geometry %.6f, where they miss it %.6f (%.1f%% of pixels)\n",
                split.mse_hit, split.mse_miss, 100 * (1 - split.hit_fraction));
    report["hit_fraction"] = split.hit_fraction;
    report["ours"]["mse_hit"] = split.mse_hit;
    report["ours"]["mse_miss"] = split.mse_miss;
  }
  if (o.no_supersampling) return;
  const auto ss = equal_time_supersampling(scene, t.view, window, result.total_seconds(),
                                           derive_seed(denoiser.config().data_seed, "supersampling", t.id), o.threads);
  const ImageErrors sse = image_errors(reference, denoiser.target(ss.colour, result.condition), W, H);
  char extra[96];
  std::snprintf(extra, sizeof extra, "  (%d spp in %.3f s)", ss.spp, ss.seconds);
  print_errors("equal-time supersampl.", sse, extra);
  report["supersampling"] = errors_json(sse);
  report["supersampling"]["spp"] = ss.spp;
  report["supersampling"]["seconds"] = ss.seconds;
}

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", v);
  return text;
}

// A test view outside the training distribution shows as inputs beyond their training range.
void print_outside_range(const InputsOutsideRange& outside) {
  std::printf("  inputs beyond their training range (|whitened| > 1):");
  if (outside.trace_values) std::printf(" trace %.2f%% of values", 100 * outside.trace_fraction());
  if (outside.trace_values && outside.feature_values) std::printf(",");
  if (outside.feature_values) std::printf(" colour and aux %.2f%%", 100 * outside.feature_fraction());
  std::printf("\n");
}

// One header line and one row, the columns experiments/denoise/run.sh reads.
std::string metrics_csv(const nlohmann::json& report, const LoadedDenoiser::Result& result, const InferOptions& o) {
  auto get = [&](const char* group, const char* key) {
    if (!report.contains(group) || !report[group].contains(key) || report[group][key].is_null()) return std::string("nan");
    return number(report[group][key].get<double>());
  };
  const std::string header =
      "features,view,ours_psnr,ours_ssim,ours_flip,input_psnr,input_ssim,input_flip,ss_psnr,ss_ssim,ss_flip,ss_spp,"
      "render_s,whiten_s,network_s,ours_mse,input_mse,ss_mse,hit_fraction,ours_mse_hit,ours_mse_miss,"
      "outside_trace,outside_features\n";
  const std::string row =
      report["features"].get<std::string>() + "," +
      (o.test_set.empty() ? "seed" + std::to_string(o.camera_seed) : o.test_set + std::to_string(o.index)) + "," +
      get("ours", "psnr") + "," + get("ours", "ssim") + "," + get("ours", "flip") + "," + get("input", "psnr") + "," +
      get("input", "ssim") + "," + get("input", "flip") + "," + get("supersampling", "psnr") + "," +
      get("supersampling", "ssim") + "," + get("supersampling", "flip") + "," + get("supersampling", "spp") + "," +
      std::to_string(result.render_seconds) + "," + std::to_string(result.whiten_seconds) + "," +
      std::to_string(result.network_seconds) + "," + get("ours", "mse") + "," + get("input", "mse") + "," +
      get("supersampling", "mse") + "," +
      (report.contains("hit_fraction") ? std::to_string(report["hit_fraction"].get<double>()) : std::string("nan")) +
      "," + get("ours", "mse_hit") + "," + get("ours", "mse_miss") + "," + number(result.outside.trace_fraction()) +
      "," + number(result.outside.feature_fraction()) + "\n";
  return header + row;
}

}  // namespace

void add_infer_options(CLI::App& app, InferOptions& o) {
  app.add_option("--model", o.model, "model directory written by train")->required();
  app.add_option("--shader", o.shader, "the shader (must be the one the model was trained on)");
  auto* seed_opt = app.add_option("--camera-seed", o.camera_seed, "a camera from the test-similar distribution");
  auto* set_opt = app.add_option("--test-set", o.test_set, "a test image")->check(CLI::IsMember({"similar", "closer", "farther"}));
  seed_opt->excludes(set_opt);
  app.add_option("--index", o.index, "image of the test set")->check(CLI::NonNegativeNumber);
  app.add_option("-o,--output", o.out, "denoised image (EXR); required unless --importance");
  app.add_option("--png", o.png, "also write the colour as an 8-bit PNG (display values as they are)");
  app.add_option("--ref", o.ref, "reference EXR to score against")->check(CLI::ExistingFile);
  app.add_option("--ref-cache", o.ref_cache, "render the reference (model's sample count) into / reuse it from this cache");
  app.add_option("--metrics-json", o.metrics_json, "write the figures as JSON");
  app.add_option("--metrics-csv", o.metrics_csv, "write the figures as a one-row CSV (for experiment scripts)");
  app.add_option("--baseline", o.baseline, "another model's output EXR (e.g. RGBx) for --side-by-side")->check(CLI::ExistingFile);
  app.add_option("--side-by-side", o.side_png, "PNG: 1 spp | baseline | ours | reference");
  app.add_flag("--no-supersampling", o.no_supersampling, "skip the equal-time supersampling baseline");
  app.add_option("--threads", o.threads, "worker threads (0 = all cores)")->check(CLI::Range(0, 1024));
  app.add_option("--precision", o.precision,
                 "the network's arithmetic: bf16 (bf16 weights and activations, fp32 sums; CPUs with AVX-512 "
                 "BF16), fp32, or auto (bf16 where the CPU has it)")
      ->check(CLI::IsMember({"auto", "fp32", "bf16"}))
      ->capture_default_str();
  app.add_flag("--whole-input", o.whole_input,
               "render the whole input (every trace channel of the frame) before the network runs, instead of "
               "band by band of rows: the same output, more memory (for comparisons; bench_infer_process)");
  auto* importance = app.add_option("--importance", o.importance,
                                    "instead of denoising: score every trace channel (paper section 6.1) over the test "
                                    "images and write the scores as a ranked:FILE importance file (.txt)");
  app.add_option("--importance-plot", o.importance_plot, "bar chart of the top channels (PNG; default: the .txt name as .png)")
      ->needs(importance);
  app.add_option("--importance-top", o.importance_top, "channels in the bar chart")->check(CLI::PositiveNumber)->needs(importance);
  auto* frames = app.add_option("--frames", o.frames,
                                "denoise a sequence of this many frames at t0 + i/30 (a per-frame model: each on its "
                                "own; a temporal model: from the two before, the first two given as their references "
                                "from --ref-cache) and report the last frame's errors and the adjacent-frame "
                                "differences (paper Appendix F)")
                     ->check(CLI::Range(2, 10000));
  app.add_option("--animation", o.animation, "with --frames: the sequence as an animated GIF")->needs(frames);
  app.add_option("--images", o.images, "with --importance: how many test images from --index on (default: all)")
      ->check(CLI::PositiveNumber)
      ->needs(importance);
  app.add_option("--compare", o.compare, "boids, fluid: further models scored on the same test (e.g. the I/O baseline)")
      ->check(CLI::ExistingDirectory);
  app.add_option("--report", o.report,
                 "boids, fluid: folder for the test's tables and plots (boids: single_step.csv, rollout.csv, "
                 "summary.md, error_by_step.png, rollout.png; fluid: scores.csv, dye_mse_by_frame.csv, summary.md, "
                 "comparison.png)");
}

namespace {

// "out/d.exr", 7 -> "out/d_007.exr".
std::string frame_path(const std::string& path, int frame) {
  if (path.empty()) return path;
  const std::filesystem::path p(path);
  char number[16];
  std::snprintf(number, sizeof number, "_%03d", frame);
  return (p.parent_path() / (p.stem().string() + number + p.extension().string())).string();
}

// Mean over pixels and channels of the squared difference of two planar images.
double mean_squared_difference(const std::vector<float>& a, const std::vector<float>& b) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += double(a[i] - b[i]) * double(a[i] - b[i]);
  return sum / double(a.size());
}

// --frames: the view's sequence. A per-frame model denoises each frame on its own; a temporal
// model (Appendix F) is given frames 0 and 1 as their references and generates every later
// frame from the two before it, as it was trained. Reported: each frame's errors, the last
// frame's (the paper's Table 2 measure), how much consecutive outputs differ next to how much
// consecutive references do, and the difference of the last two outputs.
int run_sequence(const LoadedDenoiser& denoiser, const TestView& start, const InferOptions& o) {
  const ImageWindow& window = denoiser.window();
  const int W = window.width, H = window.height;
  const bool scored = !o.ref_cache.empty();
  const int given = denoiser.temporal() ? kTemporalHistory : 0;
  std::vector<std::vector<float>> inputs, outputs, targets;
  std::vector<SeenFrame> seen;
  nlohmann::json frames = nlohmann::json::array();
  for (int i = 0; i < o.frames; ++i) {
    TestView t = start;
    t.view.time += float(i) * kFrameInterval;
    const uint64_t seed = derive_seed(denoiser.config().data_seed, "test-input", t.id, uint64_t(i));
    const LoadedDenoiser::Result result =
        i < given ? denoiser.given(t.view, seed, cached_reference(denoiser, t, o))
        : given   ? denoiser.denoise(t.view, seed, &seen[size_t(i) - 2], &seen[size_t(i) - 1])
                  : denoiser.denoise(t.view, seed);
    if (i < given)
      std::printf("frame %d/%d (t = %.4f): given, its reference\n", i + 1, o.frames, t.view.time);
    else
      std::printf("frame %d/%d (t = %.4f): %.3f s\n", i + 1, o.frames, t.view.time, result.total_seconds());
    nlohmann::json frame{{"time", t.view.time}, {"seconds", result.total_seconds()}, {"given", i < given}};
    if (scored) {
      targets.push_back(i < given ? result.output : denoiser.target(cached_reference(denoiser, t, o), result.condition));
      const ImageErrors e = image_errors(targets.back(), result.output, W, H);
      if (i >= given) print_errors("denoised", e);
      frame["ours"] = errors_json(e);
    }
    frames.push_back(frame);
    inputs.push_back(result.input_colour);
    outputs.push_back(result.output);
    seen.push_back(result.seen);
  }
  // Consecutive frames: the outputs' mean squared difference, and the references' (the
  // scene's own motion); the excess is flicker the model adds. A temporal model's pairs
  // start after its given frames.
  double ours_adjacent = 0, reference_adjacent = 0;
  const int first_pair = std::max(1, given + 1), pairs = std::max(0, o.frames - first_pair);
  for (int i = first_pair; i < o.frames; ++i) {
    ours_adjacent += mean_squared_difference(outputs[size_t(i)], outputs[size_t(i) - 1]) / pairs;
    if (scored) reference_adjacent += mean_squared_difference(targets[size_t(i)], targets[size_t(i) - 1]) / pairs;
  }
  nlohmann::json report{{"model", o.model},
                        {"temporal", denoiser.temporal()},
                        {"precision", precision_name(denoiser.precision())},
                        {"frames", frames},
                        {"ours_adjacent_mse", ours_adjacent},
                        {"adjacent_pairs_from", first_pair}};
  if (o.frames >= 2 && o.frames - 2 >= given) {
    const ImageErrors last_pair = image_errors(outputs[size_t(o.frames) - 2], outputs.back(), W, H);
    report["last_pair"] = errors_json(last_pair);
    print_errors("last two outputs", last_pair, " (their difference)");
  }
  std::printf("  adjacent frames: ours differ by MSE %.6f", ours_adjacent);
  if (scored) {
    report["reference_adjacent_mse"] = reference_adjacent;
    report["last_frame"] = frames.back()["ours"];
    std::printf(", the references by %.6f", reference_adjacent);
  }
  std::printf("\n");

  // The outputs, last: a failure above leaves none of them.
  for (int i = 0; i < o.frames; ++i) {
    write_exr(frame_path(o.out, i), colour_frame(outputs[size_t(i)], W, H), {}, false);
    if (!o.png.empty()) write_display_png(frame_path(o.png, i), outputs[size_t(i)].data(), W, H);
  }
  if (!o.animation.empty()) {
    std::vector<std::vector<float>> strips;
    for (int i = 0; i < o.frames; ++i) {
      std::vector<const std::vector<float>*> parts{&inputs[size_t(i)], &outputs[size_t(i)]};
      if (scored) parts.push_back(&targets[size_t(i)]);
      strips.push_back(side_by_side(parts, W, H));
    }
    std::vector<const float*> planes;
    for (const auto& strip : strips) planes.push_back(strip.data());
    write_display_animation(o.animation, planes, W * (scored ? 3 : 2), H, 30);
    std::printf("  animation (1 spp | ours%s): %s\n", scored ? " | reference" : "", o.animation.c_str());
  }
  if (!o.metrics_json.empty()) write_file_atomic(o.metrics_json, report.dump(1) + "\n");
  return 0;
}

}  // namespace

// A simulation model (boids, fluid) is scored by its task's test, with the models compared to it.
int run_simulation_infer(const InferOptions& o, const std::string& task) {
  if (o.report.empty()) throw UsageError("a " + task + " model is scored by its test: give --report DIR");
  if (!o.out.empty() || !o.importance.empty() || o.frames > 0 || !o.test_set.empty())
    throw UsageError("a " + task + " model takes --report, --compare and --threads only");
  std::vector<std::string> models{o.model};
  models.insert(models.end(), o.compare.begin(), o.compare.end());
  if (task == "boids") {
    const BoidsReport report = evaluate_boids(models, o.threads, &std::cerr);
    write_boids_report(report, o.report);
    std::printf("%s", boids_summary_markdown(report).c_str());
    std::printf("wrote %s/{single_step.csv,rollout.csv,summary.md,error_by_step.png,rollout.png}\n", o.report.c_str());
  } else {
    const FluidReport report = evaluate_fluid(models, o.threads, &std::cerr);
    write_fluid_report(report, o.report);
    std::printf("%s", fluid_summary_markdown(report).c_str());
    std::printf("wrote %s/{scores.csv,dye_mse_by_frame.csv,summary.md,comparison.png}\n", o.report.c_str());
  }
  return 0;
}

// The task a model directory's config.json names ("" without one; image models before the
// simulation tasks name none).
std::string model_task(const std::string& dir) {
  const ModelDir d{dir};
  if (!std::filesystem::exists(d.config())) return "";
  return nlohmann::json::parse(read_file(d.config())).value("task", "");
}

int run_infer(const InferOptions& o) {
  const std::string task = model_task(o.model);
  if (task == "boids" || task == "fluid") return run_simulation_infer(o, task);
  if (!o.compare.empty() || !o.report.empty()) throw UsageError("--compare and --report are for simulation models (boids, fluid)");
  if (!o.importance.empty()) {
    if (o.precision == "bf16") throw UsageError("--importance differentiates the network in fp32: drop --precision bf16");
    return run_importance(o);
  }
  refuse_before_work(o);
  if (o.precision == "bf16" && !kernel::bf16_available())
    throw UsageError("--precision bf16: this CPU has no AVX-512 BF16 (use auto or fp32)");
  LoadedDenoiser loaded(o.model, o.shader, o.threads, parse_precision(o.precision));
  loaded.set_banded(!o.whole_input);
  const LoadedDenoiser& denoiser = loaded;
  if (denoiser.temporal()) {
    if (o.frames <= kTemporalHistory)
      throw UsageError("a temporal model denoises sequences: give --frames N with N > " +
                       std::to_string(kTemporalHistory) + " (the paper's test: 30)");
    if (o.ref_cache.empty())
      throw UsageError("a temporal model's sequence starts from the references of its first " +
                       std::to_string(kTemporalHistory) + " frames: give --ref-cache DIR");
  }
  if (o.frames > 0) return run_sequence(denoiser, choose_view(denoiser, o), o);
  const DenoiseScene& scene = denoiser.scene();
  const ImageWindow& window = denoiser.window();
  const int W = window.width, H = window.height;
  auto read_same_size = [&](const std::string& path, const char* what) {
    const Frame f = read_exr(path);
    if (f.width != W || f.height != H)
      throw std::runtime_error(path + ": " + what + " is " + std::to_string(f.width) + "x" + std::to_string(f.height) +
                               ", expected " + std::to_string(W) + "x" + std::to_string(H));
    return f.color;
  };
  std::vector<float> reference, baseline_colour;
  if (!o.ref.empty()) {
    reference = read_same_size(o.ref, "reference");
    for (float& v : reference) v = std::isnan(v) ? 0.0f : std::clamp(v, 0.0f, 1.0f);
  }
  if (!o.baseline.empty()) baseline_colour = read_same_size(o.baseline, "baseline");

  const TestView t = choose_view(denoiser, o);
  const auto result = denoiser.denoise(t.view, derive_seed(denoiser.config().data_seed, "test-input", t.id));
  const char* features = feature_set_name(denoiser.config().features);
  std::printf("%s: %s model, %dx%d", o.out.c_str(), features, W, H);
  if (W != scene.settings.image_width || H != scene.settings.image_height)
    std::printf(" (window at %d,%d of the %dx%d image)", window.x0, window.y0, scene.settings.image_width,
                scene.settings.image_height);
  std::printf("\n");
  const char* precision = precision_name(denoiser.precision());
  std::printf("  time: shader with trace (whitened as it is stored) %.3f s, whitening the other inputs %.3f s, "
              "network (%s) %.3f s (total %.3f s)\n",
              result.render_seconds, result.whiten_seconds, precision, result.network_seconds, result.total_seconds());
  nlohmann::json report{{"model", o.model},
                        {"features", features},
                        {"precision", precision},
                        {"input", o.whole_input ? "whole" : "bands"},
                        {"render_seconds", result.render_seconds},
                        {"whiten_seconds", result.whiten_seconds},
                        {"network_seconds", result.network_seconds},
                        {"outside_range", result.outside.fraction()},
                        {"outside_range_trace", result.outside.trace_fraction()},
                        {"outside_range_features", result.outside.feature_fraction()}};
  print_outside_range(result.outside);
  if (o.ref.empty() && !o.ref_cache.empty()) reference = cached_reference(denoiser, t, o);
  if (!reference.empty() && denoiser.task().target != Task::Target::Reference) {
    reference = denoiser.target(std::move(reference), result.condition);
    std::printf("  target: the reference after task %s's post-process\n", denoiser.task().name.c_str());
  }
  if (!reference.empty()) score(denoiser, t, result, reference, o, report);

  // The outputs, last: a failure above leaves none of them.
  write_exr(o.out, colour_frame(result.output, W, H), {}, false);
  if (!o.png.empty()) write_display_png(o.png, result.output.data(), W, H);
  if (!o.side_png.empty()) {
    const auto strip = side_by_side({&result.input_colour, &baseline_colour, &result.output, &reference}, W, H);
    write_display_png(o.side_png, strip.data(), 4 * W, H);
    std::printf("  side by side (1 spp | baseline | ours | reference): %s\n", o.side_png.c_str());
  }
  if (!o.metrics_json.empty()) write_file_atomic(o.metrics_json, report.dump(1) + "\n");
  if (!o.metrics_csv.empty()) write_file_atomic(o.metrics_csv, metrics_csv(report, result, o));
  return 0;
}

}  // namespace st
