#include "apps/lib/sim/boids_config.h"

#include <nlohmann/json.hpp>
#include <stdexcept>

namespace st {

BoidsConfig boids_preset(const std::string& name) {
  BoidsConfig c;
  if (name == "cpu") return c;
  if (name == "quick") {
    c.train_flocks = 8, c.train_steps = 400;
    c.validation_flocks = 2, c.validation_steps = 200;
    c.test_flocks = 2, c.test_steps = 300;
    c.batch = 16, c.epochs = 2, c.steps_per_epoch = 20;
    c.learning_rate = 1e-3;
    c.whitening_samples = 32;
    c.test_starts = 4, c.test_m_max = 24;
    c.rollouts = 2, c.rollout_steps = 5;
    return c;
  }
  if (name == "paper") {
    c.train_flocks = 1, c.train_steps = 1790000;
    c.validation_flocks = 1, c.validation_steps = 85000;
    c.test_flocks = 1, c.test_steps = 10000;
    c.batch = 1000, c.epochs = 200, c.steps_per_epoch = 500;
    c.learning_rate = 1e-4;
    c.whitening_samples = 4000;
    return c;
  }
  throw std::invalid_argument("unknown boids preset '" + name + "' (quick, cpu, paper)");
}

#define BOIDS_CONFIG_FIELDS(X)                                                                    \
  X(program) X(features) X(boids) X(train_flocks) X(train_steps) X(validation_flocks)            \
  X(validation_steps) X(test_flocks) X(test_steps) X(m_lo) X(m_hi) X(m_decay) X(first_width)     \
  X(io_first_width) X(batch) X(epochs) X(steps_per_epoch) X(learning_rate) X(whitening_samples)   \
  X(validation_spacing) X(test_starts) X(test_m_max) X(rollouts) X(rollout_steps) X(rollout_m)    \
  X(seed) X(data_seed)

nlohmann::json to_json(const BoidsConfig& c) {
  nlohmann::json j;
  j["task"] = "boids";
#define X(field) j[#field] = c.field;
  BOIDS_CONFIG_FIELDS(X)
#undef X
  return j;
}

BoidsConfig boids_config_from_json(const nlohmann::json& j) {
  BoidsConfig c;
  try {
#define X(field) j.at(#field).get_to(c.field);
    BOIDS_CONFIG_FIELDS(X)
#undef X
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(std::string("boids config: ") + e.what());
  }
  return c;
}

}  // namespace st
