#include "apps/lib/sim/fluid_config.h"

#include <nlohmann/json.hpp>
#include <stdexcept>

namespace st {

FluidConfig fluid_preset(const std::string& name) {
  FluidConfig c;
  if (name == "cpu") return c;
  if (name == "cpu_balanced") {
    c.dye_weight = 100;
    return c;
  }
  if (name == "quick") {
    c.grid = 24;
    c.warmup_frames = 20;
    c.train_sequences = 2, c.train_frames = 30;
    c.validation_sequences = 1, c.validation_frames = 20;
    c.test_sequences = 1, c.test_frames = 20;
    c.batch = 2, c.epochs = 2, c.steps_per_epoch = 4;
    c.learning_rate = 1e-3;
    c.whitening_samples = 2;
    return c;
  }
  throw std::invalid_argument("unknown fluid preset '" + name + "' (quick, cpu, cpu_balanced)");
}

#define FLUID_CONFIG_FIELDS(X)                                                                     \
  X(program) X(features) X(grid) X(substeps) X(warmup_frames) X(train_sequences) X(train_frames) \
  X(validation_sequences) X(validation_frames) X(test_sequences) X(test_frames) X(first_width)    \
  X(batch) X(epochs) X(steps_per_epoch) X(learning_rate) X(whitening_samples)                    \
  X(validation_spacing) X(test_spacing) X(seed) X(data_seed)

nlohmann::json to_json(const FluidConfig& c) {
  nlohmann::json j;
  j["task"] = "fluid";
#define X(field) j[#field] = c.field;
  FLUID_CONFIG_FIELDS(X)
#undef X
  if (c.dye_weight != 1) j["dye_weight"] = c.dye_weight;  // absent: the released loss, as before the field
  return j;
}

FluidConfig fluid_config_from_json(const nlohmann::json& j) {
  FluidConfig c;
  try {
#define X(field) j.at(#field).get_to(c.field);
    FLUID_CONFIG_FIELDS(X)
#undef X
    c.dye_weight = j.value("dye_weight", 1.0);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(std::string("fluid config: ") + e.what());
  }
  return c;
}

}  // namespace st
