#include "apps/lib/learn/denoise_config.h"

#include <nlohmann/json.hpp>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace st {

DenoiseConfig preset_config(const std::string& preset) {
  DenoiseConfig c;
  c.preset = preset;
  if (preset == "quick") return c;
  if (preset == "paper") {
    c.train_images = 800;
    c.validation_images = 80;
    c.train_tiles = 1200;
    c.validation_tiles = 120;
    c.tile_size = 320;
    c.uniform_tile_fraction = 0;
    c.reference_spp = 0;  // the settings' value, 1000 for every shader of the suite
    c.test_reference_spp = 0;
    c.test_window = 0;
    c.epochs = 400;
    c.batch = 6;
    c.learning_rate = 1e-4;
    c.test_similar = 20;
    c.test_closer = 5;
    c.test_farther = 5;
    c.trace_strategy = "shader";
    return c;
  }
  if (preset == "cpu") {
    // See the header: the paper's protocol scaled to one session of these 2 cores.
    c.train_images = 400;
    c.validation_images = 40;
    c.train_tiles = 1200;
    c.validation_tiles = 120;
    c.tile_size = 128;
    c.uniform_tile_fraction = 0;
    c.reference_spp = 0;
    c.test_reference_spp = 0;
    c.test_window = 0;
    c.epochs = 24;
    c.batch = 6;
    c.learning_rate = 2e-4;
    c.lr_schedule = "cosine";
    c.warmup_steps = 200;
    c.trace_strategy = "shader";
    c.test_similar = 20;
    c.test_closer = 5;
    c.test_farther = 5;
    return c;
  }
  throw std::invalid_argument("unknown preset '" + preset + "' (expected quick, cpu or paper)");
}

double scheduled_learning_rate(const DenoiseConfig& c, long step, long total_steps) {
  if (c.warmup_steps > 0 && step < c.warmup_steps) return c.learning_rate * double(step + 1) / double(c.warmup_steps);
  const long span = std::max(1L, total_steps - c.warmup_steps);
  const double t = std::clamp(double(step - c.warmup_steps) / double(span), 0.0, 1.0);
  if (c.lr_schedule == "constant") return c.learning_rate;
  if (c.lr_schedule == "cosine") return c.learning_rate * 0.5 * (1 + std::cos(3.14159265358979323846 * t));
  if (c.lr_schedule == "step") return c.learning_rate * (t < 0.5 ? 1.0 : t < 0.75 ? 0.1 : 0.01);
  throw std::invalid_argument("unknown learning-rate schedule '" + c.lr_schedule + "' (expected constant, cosine or step)");
}

std::string DenoiseConfig::tile_selection_key() const {
  return "shader=" + shader + " images=" + std::to_string(train_images) + "/" + std::to_string(validation_images) +
         " tiles=" + std::to_string(train_tiles) + "/" + std::to_string(validation_tiles) + " size=" +
         std::to_string(tile_size) + " uniform=" + std::to_string(uniform_tile_fraction) +
         " seed=" + std::to_string(data_seed);
}

nlohmann::json to_json(const DenoiseConfig& c) {
  return {{"shader", c.shader},
          {"task", c.task},
          {"preset", c.preset},
          {"features", feature_set_name(c.features)},
          {"train_images", c.train_images},
          {"validation_images", c.validation_images},
          {"train_tiles", c.train_tiles},
          {"validation_tiles", c.validation_tiles},
          {"tile_size", c.tile_size},
          {"margin", c.margin},
          {"uniform_tile_fraction", c.uniform_tile_fraction},
          {"reference_spp", c.reference_spp},
          {"test_reference_spp", c.test_reference_spp},
          {"test_window", c.test_window},
          {"epochs", c.epochs},
          {"batch", c.batch},
          {"learning_rate", c.learning_rate},
          {"seed", c.seed},
          {"data_seed", c.data_seed},
          {"loss", c.loss},
          {"gan_weight", c.gan_weight},
          {"discriminator_interval", c.discriminator_interval},
          {"temporal_frames", c.temporal_frames},
          {"temporal_init", c.temporal_init},
          {"lr_schedule", c.lr_schedule},
          {"warmup_steps", c.warmup_steps},
          {"trace_strategy", c.trace_strategy},
          {"trace_target", c.trace_target},
          {"trace_order", c.trace_order},
          {"emulate_branches", c.emulate_branches},
          {"ours_includes_rgbx", c.ours_includes_rgbx},
          {"released_whitening_edge_cases", c.released_whitening_edge_cases},
          {"test_similar", c.test_similar},
          {"test_closer", c.test_closer},
          {"test_farther", c.test_farther}};
}

DenoiseConfig denoise_config_from_json(const nlohmann::json& j) {
  DenoiseConfig c;
  c.shader = j.at("shader");
  c.task = j.value("task", "denoise");  // runs made before there were other tasks
  c.preset = j.at("preset");
  c.features = parse_feature_set(j.at("features"));
  c.train_images = j.at("train_images");
  c.validation_images = j.at("validation_images");
  c.train_tiles = j.at("train_tiles");
  c.validation_tiles = j.at("validation_tiles");
  c.tile_size = j.at("tile_size");
  c.margin = j.at("margin");
  c.reference_spp = j.at("reference_spp");
  // Absent in runs made before these settings existed: their behaviour.
  c.uniform_tile_fraction = j.value("uniform_tile_fraction", 0.0);
  c.test_reference_spp = j.value("test_reference_spp", c.reference_spp);
  c.test_window = j.value("test_window", 0);
  c.epochs = j.at("epochs");
  c.batch = j.at("batch");
  c.learning_rate = j.at("learning_rate");
  c.seed = j.at("seed");
  c.data_seed = j.value("data_seed", c.seed);  // runs made before the split used one seed for both
  c.loss = j.at("loss");
  c.gan_weight = j.value("gan_weight", 0.0);
  c.discriminator_interval = j.value("discriminator_interval", 8);
  c.temporal_frames = j.value("temporal_frames", 0);
  c.temporal_init = j.value("temporal_init", std::string("xavier"));
  c.trace_target = j.at("trace_target");
  c.lr_schedule = j.value("lr_schedule", std::string("constant"));
  c.warmup_steps = j.value("warmup_steps", 0);
  c.trace_strategy = j.value("trace_strategy", std::string("uniform"));
  c.trace_order = j.value("trace_order", std::string("program"));
  c.emulate_branches = j.value("emulate_branches", false);
  c.ours_includes_rgbx = j.value("ours_includes_rgbx", true);
  c.released_whitening_edge_cases = j.value("released_whitening_edge_cases", true);
  c.test_similar = j.at("test_similar");
  c.test_closer = j.at("test_closer");
  c.test_farther = j.at("test_farther");
  // A hand-edited or damaged file must fail here, naming the field, not deep in a layer.
  auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("config: ") + what);
  };
  require(c.train_images > 0 && c.validation_images > 0, "image counts must be positive");
  require(c.train_tiles > 0 && c.validation_tiles > 0, "tile counts must be positive");
  require(c.tile_size > 0 && c.margin >= 0, "tile_size must be positive and margin >= 0");
  require(c.reference_spp >= 0 && c.test_reference_spp >= 0, "sample counts must be >= 0 (0: the settings' count)");
  require(c.test_window >= 0, "test_window must be >= 0");
  require(c.epochs > 0 && c.batch > 0, "epochs and batch must be positive");
  require(std::isfinite(c.learning_rate) && c.learning_rate > 0, "learning_rate must be a positive number");
  require(c.uniform_tile_fraction >= 0 && c.uniform_tile_fraction <= 1, "uniform_tile_fraction must be in [0, 1]");
  require(c.trace_target > 0 && c.warmup_steps >= 0, "trace_target must be positive and warmup_steps >= 0");
  require(c.temporal_frames == 0 || c.temporal_frames >= 3,
          "temporal_frames must be 0 (per-frame model) or at least 3 (two given, one generated)");
  require(c.temporal_init == "xavier" || c.temporal_init == "identity", "temporal_init must be xavier or identity");
  require(c.test_similar >= 0 && c.test_closer >= 0 && c.test_farther >= 0, "test counts must be >= 0");
  return c;
}

}  // namespace st
