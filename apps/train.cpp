// train: fits the denoising network of one shader (apps/lib/learn/training.h), or the corrector
// of a simulation program's coarse step (boids: apps/lib/sim/boids_training.h, fluid:
// apps/lib/sim/fluid_training.h).
//   train --shader shaders/mandelbrot.glsl --task denoise --features trace --preset quick --out runs/m
//   train --task boids --features trace|io --preset cpu --out runs/boids/trace-s1
//   train --task fluid --features trace|io --preset cpu --out runs/fluid/trace-s1
//   mpirun -np R train ...   data-parallel over R ranks (apps/lib/learn/ranks.h)
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <string>
#include <nlohmann/json.hpp>

#include "apps/lib/cli.h"
#include "apps/lib/learn/denoise_config.h"
#include "apps/lib/learn/ranks.h"
#include "apps/lib/learn/shared_training.h"
#include "apps/lib/learn/training.h"
#include "apps/lib/sim/boids_training.h"
#include "apps/lib/sim/fluid_training.h"
#include "compiler/passes/subsample.h"

int main(int argc, char** argv) {
  CLI::App app{"Train a denoiser that learns from shader program traces."};
  std::string shader, task = "denoise", features = "trace", preset = "quick", out, loss, cache;
  std::string trace, trace_order, lr_schedule;
  int trace_length = 0, warmup = -1, discriminator_interval = 0;
  std::optional<double> gan_weight;
  bool show_config = false, no_rgbx_in_trace = false, paper_whitening_edges = false, emulate_branches = false;
  bool mpi = false;
  int epochs = 0, images = 0, tiles = 0, tile_size = 0, batch = 0, threads = 0, spp = 0, test_spp = 0;
  int test_window = -1, temporal_frames = 0;
  std::string temporal_init;
  std::optional<double> lr, uniform_tiles;
  long seed = -1, data_seed = -1, stop_after_steps = -1;
  std::vector<std::string> shared;
  app.add_option("--shader", shader, "the shader, shaders/X.glsl (settings: shaders/X.json)")->check(CLI::ExistingFile);
  app.add_option("--shared", shared,
                 "instead of --shader: one network for these shaders (paper 6.3): per shader its own layers 1-4, "
                 "layers 5-13 shared, trained shader by shader each epoch into OUT/<shader name>/ "
                 "(apps/lib/learn/shared_training.h)")
      ->check(CLI::ExistingFile)
      ->excludes("--shader");
  app.add_option("--task", task,
                 "what to learn (apps/lib/learn/task.h): denoise (1 spp -> many), simplified (the settings' "
                 "simplified variant -> the full shader, paper 5.2), blur (-> the reference after a depth-dependent "
                 "defocus blur; the blur size is an extra input channel, 5.3), sharpen (-> the reference after local "
                 "Laplacian sharpening, 5.3), simplified_sharpen (the simplified variant -> the full shader sharpened), "
                 "boids (correct a coarse step of a flock simulation, 5.4; --shader defaults to shaders/boids.glsl), "
                 "fluid (the fine frames a coarse fluid step spans, Appendix I; --shader defaults to shaders/fluid.glsl)")
      ->check(CLI::IsMember({"denoise", "simplified", "blur", "sharpen", "simplified_sharpen", "boids", "fluid"}))
      ->capture_default_str();
  app.add_option("--features", features, "network input: trace (ours), rgbx or rgb; for boids and fluid trace or io")
      ->check(CLI::IsMember({"trace", "rgbx", "rgb", "io"}));
  app.add_option("--preset", preset, "protocol (apps/lib/learn/denoise_config.h): quick (minutes), cpu (about an hour), paper; fluid also cpu_balanced (apps/lib/sim/fluid_config.h)")
      ->check(CLI::IsMember({"quick", "cpu", "paper", "cpu_balanced"}));
  app.add_option("--out", out, "model directory (created; rerun with the same arguments to resume)");
  app.add_flag("--ablate-rgbx-in-trace", no_rgbx_in_trace,
               "ablation: subsampling may drop colour and aux, ours does not get the RGBx inputs appended");
  app.add_flag("--ablate-whitening-edges", paper_whitening_edges,
               "ablation: whitening squashes equal-percentile channels and maps constants to 0");
  app.add_flag("--show-config", show_config, "print every number of the resolved protocol as JSON and exit");
  app.add_option("--epochs", epochs, "override the preset's epoch count")->check(CLI::PositiveNumber);
  app.add_option("--images", images, "override the number of training images (validation: a quarter)")
      ->check(CLI::PositiveNumber);
  app.add_option("--tiles", tiles, "override the number of training tiles")->check(CLI::PositiveNumber);
  app.add_option("--tile-size", tile_size, "override the tile size in pixels")->check(CLI::PositiveNumber);
  app.add_option("--batch", batch, "override the batch size")->check(CLI::PositiveNumber);
  app.add_option("--lr", lr, "override the Adam learning rate");
  app.add_option("--spp", spp, "override the sample count of the training references")->check(CLI::PositiveNumber);
  app.add_option("--test-spp", test_spp, "override the sample count of the test references")->check(CLI::PositiveNumber);
  app.add_option("--test-window", test_window, "side of the centred square scored per test image (0 = whole image)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--uniform-tiles", uniform_tiles, "share of the training tiles drawn uniformly");
  app.add_option("--seed", seed, "training seed (weights, tile order, input jitter)")->check(CLI::NonNegativeNumber);
  app.add_option("--data-seed", data_seed, "data seed (cameras, tiles, references, test set)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--threads", threads, "worker threads (0 = all cores)")->check(CLI::Range(0, 1024));
  app.add_option("--loss", loss, "training loss")->check(CLI::IsMember({"l2", "l2+ssim"}));
  app.add_option("--lr-schedule", lr_schedule, "learning-rate schedule after the warm-up")
      ->check(CLI::IsMember({"constant", "cosine", "step"}));
  app.add_option("--warmup", warmup, "linear learning-rate warm-up steps")->check(CLI::NonNegativeNumber);
  app.add_option("--gan", gan_weight,
                 "weight of the conditional PatchGAN term in the generator's loss (paper 5.2; the released "
                 "simplified-shader runs use 0.05; 0 = none); tiles must be at least 34 pixels")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--discriminator-interval", discriminator_interval,
                 "update the discriminator on every Nth generator step")
      ->check(CLI::PositiveNumber);
  auto* temporal_option = app.add_option("--temporal-frames", temporal_frames,
                 "a temporal model (paper Appendix F): train on sequences of this many frames 1/30 s apart (the "
                 "paper's 8), each generated from the two before; --batch then counts sequences (default 1) and "
                 "--tiles sequences; --gan adds the temporal PatchGAN")
      ->check(CLI::Range(3, 64));
  app.add_option("--temporal-init", temporal_init,
                 "with --temporal-frames: how layers 2-4 start: xavier (as released) or identity (as a per-frame "
                 "model's, the previous frames' planes with zero weights)")
      ->check(CLI::IsMember({"xavier", "identity"}))
      ->needs(temporal_option);
  app.add_option("--trace", trace,
                 "trace subsampling STRATEGY[:LENGTH]: shader (the settings' released choice), " +
                     st::trace_strategy_forms());
  app.add_option("--trace-length", trace_length, "target trace length of the subsampling strategies")
      ->check(CLI::PositiveNumber);
  app.add_option("--trace-order", trace_order, "trace order before subsampling")
      ->check(CLI::IsMember({"program", "depth_first"}));
  app.add_flag("--emulate-branches", emulate_branches,
               "zero the trace values of branches not taken and of loop iterations after the exit (Appendix G)");
  app.add_option("--cache", cache, "reference cache directory (default OUT/references)");
  app.add_option("--stop-after-steps", stop_after_steps, "test hook: exit abruptly after this many steps")
      ->group("");
  app.add_flag("--mpi", mpi, "run over MPI even when not started by mpirun (which starts it anyway)");
  if (const auto code = st::parse_command_line(app, argc, argv)) return *code;
  try {
    st::start_ranks(&argc, &argv, mpi);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "train: error: %s\n", e.what());
    return st::kExitUsage;
  }
  const st::Ranks& ranks = st::Ranks::world();

  // CLI11's range checks let NaN through (every comparison with it is false).
  const int status = st::run_command(ranks.size() > 1 ? ("train (rank " + std::to_string(ranks.rank()) + ")").c_str() : "train", [&] {
    if (lr && !(std::isfinite(*lr) && *lr > 0)) throw st::UsageError("--lr must be a positive number");
    if (uniform_tiles && !(*uniform_tiles >= 0 && *uniform_tiles <= 1))
      throw st::UsageError("--uniform-tiles must be between 0 and 1");
    // A simulation task: its preset, the flags it shares with the image tasks, its training.
    auto train_simulation = [&](auto config, auto train_task) {
      if (!shader.empty()) config.program = shader;
      if (features != "trace" && features != "io") throw st::UsageError("--task " + task + ": features are trace or io");
      config.features = features;
      if (epochs) config.epochs = epochs;
      if (batch) config.batch = batch;
      if (lr) config.learning_rate = *lr;
      if (seed >= 0) config.seed = uint64_t(seed);
      if (data_seed >= 0) config.data_seed = uint64_t(data_seed);
      if (show_config) {
        std::cout << st::to_json(config).dump(1) << "\n";
        return 0;
      }
      if (out.empty()) throw st::UsageError("--out is required");
      if (ranks.size() > 1) throw st::UsageError("--task " + task + " runs in one process");
      st::TrainRunOptions options;
      options.threads = threads;
      options.stop_after_steps = stop_after_steps;
      options.log = &std::cerr;
      train_task(config, out, options);
      return 0;
    };
    if (task == "boids") return train_simulation(st::boids_preset(preset), st::train_boids);
    if (task == "fluid") return train_simulation(st::fluid_preset(preset), st::train_fluid);
    if (features == "io") throw st::UsageError("--features io is the simulation tasks' baseline (--task boids, fluid)");
    if (shader.empty() && shared.empty()) throw st::UsageError("--shader (or --shared) is required");
    st::DenoiseConfig config = st::preset_config(preset);
    config.shader = shared.empty() ? shader : shared[0];
    config.task = task;
    config.features = st::parse_feature_set(features);
    if (epochs) config.epochs = epochs;
    if (images) {
      config.train_images = images;
      config.validation_images = std::max(1, images / 4);
    }
    if (tiles) {
      config.train_tiles = tiles;
      config.validation_tiles = std::max(1, tiles / 8);
    }
    if (tile_size) config.tile_size = tile_size;
    if (batch) config.batch = batch;
    if (lr) config.learning_rate = *lr;
    if (spp) config.reference_spp = spp;
    if (test_spp) config.test_reference_spp = test_spp;
    if (test_window >= 0) config.test_window = test_window;
    if (uniform_tiles) config.uniform_tile_fraction = *uniform_tiles;
    if (seed >= 0) config.seed = uint64_t(seed);
    if (data_seed >= 0) config.data_seed = uint64_t(data_seed);
    if (!loss.empty()) config.loss = loss;
    if (!lr_schedule.empty()) config.lr_schedule = lr_schedule;
    if (warmup >= 0) config.warmup_steps = warmup;
    if (gan_weight) config.gan_weight = *gan_weight;
    if (discriminator_interval) config.discriminator_interval = discriminator_interval;
    if (temporal_frames) {
      if (!shared.empty()) throw st::UsageError("--temporal-frames trains one shader's model, not --shared");
      config.temporal_frames = temporal_frames;
      if (!temporal_init.empty()) config.temporal_init = temporal_init;
      if (!batch) config.batch = 1;  // the paper's one sequence per step
    }
    if (!trace.empty()) {
      // STRATEGY:LENGTH gives the length in the strategy's own spelling (shadec's); an
      // explicit --trace-length wins. "shader" is train's own name for the settings' choice.
      int length_in_strategy = 0;
      try {
        config.trace_strategy = trace == "shader" ? trace : st::split_strategy_and_target(trace, &length_in_strategy);
      } catch (const std::invalid_argument& e) {
        throw st::UsageError(std::string("--trace: ") + e.what());
      }
      if (length_in_strategy) config.trace_target = length_in_strategy;
    }
    if (trace_length) config.trace_target = trace_length;
    if (emulate_branches) config.emulate_branches = true;
    if (!trace_order.empty()) config.trace_order = trace_order;
    if (no_rgbx_in_trace) config.ours_includes_rgbx = false;
    if (paper_whitening_edges) config.released_whitening_edge_cases = false;
    if (show_config) {
      std::cout << st::to_json(config).dump(1) << "\n";
      return 0;
    }
    if (out.empty()) throw st::UsageError("--out is required");
    st::TrainRunOptions options;
    options.threads = threads;
    options.cache_dir = cache;
    options.stop_after_steps = stop_after_steps;
    options.log = &std::cerr;
    if (!shared.empty()) {
      if (ranks.size() > 1) throw st::UsageError("--shared runs in one process");
      std::vector<st::DenoiseConfig> configs;
      for (const std::string& s : shared) {
        configs.push_back(config);
        configs.back().shader = s;
      }
      st::train_shared(configs, out, options);
      return 0;
    }
    st::train_denoiser(config, out, options);
    return 0;
  });
  // A rank that fails ends the whole run: the others would wait for it at the next reduction.
  if (status != 0 && ranks.size() > 1) ranks.abort_all(status);
  return status;
}
