// infer: runs a trained denoiser on a full image and, given a reference, scores it against
// the 1-spp input and equal-time supersampling (apps/lib/evaluation.h).
//   infer --model runs/m --shader shaders/mandelbrot.glsl --test-set similar --index 0 -o out.exr
//         [--png out.png] [--ref ref.exr | --ref-cache DIR] [--metrics-json m.json]
//         [--baseline rgbx.exr --side-by-side cmp.png]
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "apps/lib/atomic_file.h"
#include "apps/lib/cli.h"
#include "apps/lib/dataset.h"
#include "apps/lib/evaluation.h"
#include "apps/lib/output_paths.h"
#include "apps/lib/reference_cache.h"
#include "runtime/exr_io.h"
#include "runtime/image_io.h"

namespace {

st::Frame colour_frame(const std::vector<float>& colour, int w, int h) {
  st::Frame f;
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

void print_errors(const char* name, const st::ImageErrors& e, const std::string& extra = "") {
  std::printf("  %-22s PSNR %6.2f dB  SSIM %.4f  FLIP %.4f%s\n", name, e.psnr, e.ssim, e.flip, extra.c_str());
}

nlohmann::json errors_json(const st::ImageErrors& e) {
  return {{"psnr", e.psnr}, {"ssim", e.ssim}, {"flip", e.flip}, {"mse", e.mse}};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Denoise a 1-sample render with a trained model and score it."};
  std::string model, shader, test_set, out, png, ref, ref_cache, metrics_json, metrics_csv, baseline, side_png;
  long camera_seed = -1;
  int index = 0, threads = 0;
  bool no_supersampling = false;
  app.add_option("--model", model, "model directory written by train")->required();
  app.add_option("--shader", shader, "the shader (must be the one the model was trained on)");
  auto* seed_opt = app.add_option("--camera-seed", camera_seed, "a camera from the test-similar distribution");
  auto* set_opt = app.add_option("--test-set", test_set, "a test image")->check(CLI::IsMember({"similar", "closer", "farther"}));
  seed_opt->excludes(set_opt);
  app.add_option("--index", index, "image of the test set")->check(CLI::NonNegativeNumber);
  app.add_option("-o,--output", out, "denoised image (EXR)")->required();
  app.add_option("--png", png, "also write the colour as an 8-bit PNG (display values as they are)");
  app.add_option("--ref", ref, "reference EXR to score against")->check(CLI::ExistingFile);
  app.add_option("--ref-cache", ref_cache, "render the reference (model's sample count) into / reuse it from this cache");
  app.add_option("--metrics-json", metrics_json, "write the figures as JSON");
  app.add_option("--metrics-csv", metrics_csv, "write the figures as a one-row CSV (for experiment scripts)");
  app.add_option("--baseline", baseline, "another model's output EXR (e.g. RGBx) for --side-by-side")->check(CLI::ExistingFile);
  app.add_option("--side-by-side", side_png, "PNG: 1 spp | baseline | ours | reference");
  app.add_flag("--no-supersampling", no_supersampling, "skip the equal-time supersampling baseline");
  app.add_option("--threads", threads, "worker threads (0 = all cores)")->check(CLI::Range(0, 1024));
  if (const auto code = st::parse_command_line(app, argc, argv)) return *code;
  return st::run_command("infer", [&] {
    if (camera_seed < 0 && test_set.empty()) throw st::UsageError("give --camera-seed N or --test-set similar|closer|farther");
    // Everything that can be refused is refused before the work; every file is written after it.
    if (out.empty()) throw st::UsageError("-o needs a file name");
    const bool has_reference = !ref.empty() || !ref_cache.empty();
    if (!side_png.empty() && (baseline.empty() || !has_reference))
      throw st::UsageError("--side-by-side needs --baseline and a reference (--ref or --ref-cache)");
    if (!metrics_csv.empty() && !has_reference) throw st::UsageError("--metrics-csv needs a reference (--ref or --ref-cache)");
    // The model's files are inputs too: infer never writes into the model.
    std::vector<std::string> inputs = {shader, ref, baseline};
    std::error_code ec;
    for (const auto& entry : std::filesystem::directory_iterator(model, ec)) inputs.push_back(entry.path().string());
    st::check_output_files({{"-o", out, ".exr"},
                            {"--png", png, ".png"},
                            {"--side-by-side", side_png, ".png"},
                            {"--metrics-json", metrics_json, ".json"},
                            {"--metrics-csv", metrics_csv, ".csv"}},
                           inputs);
    const st::LoadedDenoiser denoiser(model, shader, threads);
    const st::DenoiseScene& scene = denoiser.scene();
    const st::ImageWindow& window = denoiser.window();
    const int W = window.width, H = window.height;
    auto read_same_size = [&](const std::string& path, const char* what) {
      const st::Frame f = st::read_exr(path);
      if (f.width != W || f.height != H)
        throw std::runtime_error(path + ": " + what + " is " + std::to_string(f.width) + "x" + std::to_string(f.height) +
                                 ", expected " + std::to_string(W) + "x" + std::to_string(H));
      return f.color;
    };
    std::vector<float> reference, baseline_colour;
    if (!ref.empty()) {
      reference = read_same_size(ref, "reference");
      for (float& v : reference) v = std::isnan(v) ? 0.0f : std::clamp(v, 0.0f, 1.0f);
    }
    if (!baseline.empty()) baseline_colour = read_same_size(baseline, "baseline");
    st::CameraSample view;
    uint64_t view_id = 0;
    if (camera_seed >= 0) {
      view = scene.views("test_similar", 1, uint64_t(camera_seed))[0];
      view_id = uint64_t(camera_seed);
    } else {
      const auto views = st::test_views(scene, denoiser.config(), test_set);
      if (index >= int(views.size()))
        throw std::runtime_error("--index " + std::to_string(index) + ": the " + test_set + " test set has " +
                                 std::to_string(views.size()) + " images");
      view = views[size_t(index)];
      view_id = uint64_t(index) + (test_set == "similar" ? 0 : test_set == "closer" ? 1000 : 2000);
    }
    const auto result = denoiser.denoise(view, st::derive_seed(denoiser.config().data_seed, "test-input", view_id));
    std::printf("%s: %s model, %dx%d", out.c_str(), st::feature_set_name(denoiser.config().features), W, H);
    if (W != scene.settings.image_width || H != scene.settings.image_height)
      std::printf(" (window at %d,%d of the %dx%d image)", window.x0, window.y0, scene.settings.image_width, scene.settings.image_height);
    std::printf("\n");
    std::printf("  time: shader with trace %.3f s, whitening %.3f s, network %.3f s (total %.3f s)\n",
                result.render_seconds, result.whiten_seconds, result.network_seconds, result.total_seconds());
    nlohmann::json report{{"model", model},
                          {"features", st::feature_set_name(denoiser.config().features)},
                          {"render_seconds", result.render_seconds},
                          {"whiten_seconds", result.whiten_seconds},
                          {"network_seconds", result.network_seconds}};

    if (ref.empty() && !ref_cache.empty()) {
      st::ReferenceKey key;
      key.scene_hash = scene.scene_hash;
      key.camera = view.camera;
      key.time = view.time;
      key.image_width = scene.settings.image_width;
      key.image_height = scene.settings.image_height;
      key.x0 = window.x0;
      key.y0 = window.y0;
      key.width = W;
      key.height = H;
      key.spp = denoiser.config().test_reference_spp > 0 ? denoiser.config().test_reference_spp : scene.settings.reference_spp;
      key.sigma = scene.settings.reference_sigma;
      key.seed = st::derive_seed(denoiser.config().data_seed, "test-reference", view_id);
      st::ReferenceCache cache(ref_cache);
      bool rendered = false;
      reference = cache.get(key, *scene.renderer, threads, &rendered);
      std::printf("  reference: %d spp (%s)\n", key.spp, rendered ? "rendered" : "cached");
    }
    if (!reference.empty()) {
      const st::ImageErrors ours = st::image_errors(reference, result.output, W, H);
      const st::ImageErrors input = st::image_errors(reference, result.input_colour, W, H);
      print_errors("ours", ours);
      print_errors("1 spp input", input);
      report["ours"] = errors_json(ours);
      report["input"] = errors_json(input);
      // Pixels whose ray misses the geometry see 0 in every hit field: a kind of input apart.
      const std::vector<float> hits = scene.renderer->pixel_hits(scene.request(view, threads, window));
      if (!hits.empty()) {
        const st::HitSplitErrors split = st::hit_split_errors(reference, result.output, hits, W, H);
        std::printf("  ours MSE where the rays hit the geometry %.6f, where they miss it %.6f (%.1f%% of pixels)\n",
                    split.mse_hit, split.mse_miss, 100 * (1 - split.hit_fraction));
        report["hit_fraction"] = split.hit_fraction;
        report["ours"]["mse_hit"] = split.mse_hit;
        report["ours"]["mse_miss"] = split.mse_miss;
      }
      if (!no_supersampling) {
        const auto ss = st::equal_time_supersampling(scene, view, window, result.total_seconds(),
                                                     st::derive_seed(denoiser.config().data_seed, "supersampling", view_id),
                                                     threads);
        const st::ImageErrors sse = st::image_errors(reference, ss.colour, W, H);
        char extra[96];
        std::snprintf(extra, sizeof extra, "  (%d spp in %.3f s)", ss.spp, ss.seconds);
        print_errors("equal-time supersampl.", sse, extra);
        report["supersampling"] = errors_json(sse);
        report["supersampling"]["spp"] = ss.spp;
        report["supersampling"]["seconds"] = ss.seconds;
      }
    }
    // The outputs, last: a failure above leaves none of them.
    st::write_exr(out, colour_frame(result.output, W, H), {}, false);
    if (!png.empty()) st::write_display_png(png, result.output.data(), W, H);
    if (!side_png.empty()) {
      const auto strip = side_by_side({&result.input_colour, &baseline_colour, &result.output, &reference}, W, H);
      st::write_display_png(side_png, strip.data(), 4 * W, H);
      std::printf("  side by side (1 spp | baseline | ours | reference): %s\n", side_png.c_str());
    }
    if (!metrics_json.empty()) st::write_file_atomic(metrics_json, report.dump(1) + "\n");
    if (!metrics_csv.empty()) {
      auto get = [&](const char* group, const char* key) {
        if (!report.contains(group) || !report[group].contains(key) || report[group][key].is_null())
          return std::string("nan");
        char text[32];
        std::snprintf(text, sizeof text, "%.9g", report[group][key].get<double>());
        return std::string(text);
      };
      const std::string header =
          "features,view,ours_psnr,ours_ssim,ours_flip,input_psnr,input_ssim,input_flip,ss_psnr,ss_ssim,ss_flip,ss_spp,"
          "render_s,whiten_s,network_s,ours_mse,input_mse,ss_mse,hit_fraction,ours_mse_hit,ours_mse_miss\n";
      const std::string row = std::string(st::feature_set_name(denoiser.config().features)) + "," +
                              (test_set.empty() ? "seed" + std::to_string(camera_seed) : test_set + std::to_string(index)) +
                              "," + get("ours", "psnr") + "," + get("ours", "ssim") + "," + get("ours", "flip") + "," +
                              get("input", "psnr") + "," + get("input", "ssim") + "," + get("input", "flip") + "," +
                              get("supersampling", "psnr") + "," + get("supersampling", "ssim") + "," +
                              get("supersampling", "flip") + "," + get("supersampling", "spp") + "," +
                              std::to_string(result.render_seconds) + "," + std::to_string(result.whiten_seconds) + "," +
                              std::to_string(result.network_seconds) + "," + get("ours", "mse") + "," +
                              get("input", "mse") + "," + get("supersampling", "mse") + "," +
                              (report.contains("hit_fraction") ? std::to_string(report["hit_fraction"].get<double>())
                                                               : std::string("nan")) +
                              "," + get("ours", "mse_hit") + "," + get("ours", "mse_miss") + "\n";
      st::write_file_atomic(metrics_csv, header + row);
    }
    return 0;
  });
}
