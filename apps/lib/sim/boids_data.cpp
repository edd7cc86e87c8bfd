#include "apps/lib/sim/boids_data.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <stdexcept>
#include <string>

#include "apps/lib/progress.h"
#include "apps/lib/sim/boids_config.h"

namespace st {

std::vector<float> random_flock(int boids, std::mt19937_64& rng) {
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::vector<float> s(size_t(boids) * kAgentStateSize);
  for (int b = 0; b < boids; ++b) {
    float* x = s.data() + size_t(b) * kAgentStateSize;
    x[0] = 1.5f * (128.0f * (0.1f + 0.9f * unit(rng)) - 64.0f);
    x[1] = 128.0f * (0.1f + 0.9f * unit(rng)) - 64.0f;
    x[2] = 0.5f * unit(rng) - 0.25f;
    x[3] = 0.5f * unit(rng) - 0.25f;
  }
  return s;
}

BoidsTrajectories simulate_fine_trajectories(const Simulator& simulator, int flocks, int steps, uint64_t seed,
                                             std::ostream* log) {
  if (flocks <= 0 || steps <= 0) throw std::invalid_argument("boids trajectories need flocks and steps");
  BoidsTrajectories t;
  t.flocks = flocks, t.steps = steps, t.boids = simulator.agents();
  const size_t flock_size = t.flock_size();
  t.states.resize(size_t(flocks) * (size_t(steps) + 1) * flock_size);
  std::mt19937_64 rng(seed);
  std::vector<float> current(size_t(flocks) * flock_size), next;
  for (int f = 0; f < flocks; ++f) {
    const std::vector<float> start = random_flock(t.boids, rng);
    std::copy(start.begin(), start.end(), current.begin() + f * flock_size);
  }
  const std::vector<float> dt(size_t(flocks), boids_step_length(1));
  for (int step = 0;; ++step) {
    for (int f = 0; f < flocks; ++f)
      std::memcpy(t.state(f, step), current.data() + f * flock_size, flock_size * sizeof(float));
    if (step == steps) break;
    simulator.step(current, dt, next);
    current.swap(next);
    if (log && (step + 1) % 500 == 0)
      progress(log, "  fine simulation: step " + std::to_string(step + 1) + "/" + std::to_string(steps), false);
  }
  if (log) progress(log, "  fine simulation: " + std::to_string(flocks) + " flocks x " + std::to_string(steps) + " steps", true);
  return t;
}

StepMultipliers::StepMultipliers(int lo, int hi, double decay) : lo_(lo), hi_(hi) {
  if (lo < 1 || hi < lo || !(decay > 0)) throw std::invalid_argument("step multipliers need 1 <= lo <= hi and decay > 0");
  double sum = 0;
  for (int m = lo; m <= hi; ++m) cumulative_.push_back(sum += std::pow(decay, -m));
  for (double& c : cumulative_) c /= sum;
}

double StepMultipliers::probability(int m) const {
  if (m < lo_ || m > hi_) return 0;
  const size_t i = size_t(m - lo_);
  return cumulative_[i] - (i ? cumulative_[i - 1] : 0.0);
}

int StepMultipliers::draw(std::mt19937_64& rng) const {
  const double u = std::uniform_real_distribution<double>(0, 1)(rng);
  const size_t i = size_t(std::lower_bound(cumulative_.begin(), cumulative_.end(), u) - cumulative_.begin());
  return lo_ + int(std::min(i, cumulative_.size() - 1));
}

BoidsSample draw_sample(const BoidsTrajectories& data, const StepMultipliers& multipliers, std::mt19937_64& rng) {
  BoidsSample s;
  s.m = multipliers.draw(rng);
  s.flock = std::uniform_int_distribution<int>(0, data.flocks - 1)(rng);
  s.start = std::uniform_int_distribution<int>(0, data.steps - s.m)(rng);
  return s;
}

std::vector<int> random_boid_order(int boids, std::mt19937_64& rng) {
  std::vector<int> order(static_cast<size_t>(boids));
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  return order;
}

void gather_sample(const BoidsTrajectories& data, const BoidsSample& sample, const std::vector<int>& order,
                   float* input, float* target) {
  if (sample.start < 0 || sample.start + sample.m > data.steps || sample.flock < 0 || sample.flock >= data.flocks)
    throw std::out_of_range("boids sample outside its trajectories");
  const float* from = data.state(sample.flock, sample.start);
  const float* to = data.state(sample.flock, sample.start + sample.m);
  for (size_t b = 0; b < order.size(); ++b) {
    std::memcpy(input + b * kAgentStateSize, from + size_t(order[b]) * kAgentStateSize, kAgentStateSize * sizeof(float));
    std::memcpy(target + b * kAgentStateSize, to + size_t(order[b]) * kAgentStateSize, kAgentStateSize * sizeof(float));
  }
}

}  // namespace st
