// The boids data (paper §5.4; docs/REPRODUCTION.md §25): fine-step trajectories of flocks
// from the released random starts, the step-multiplier distribution, and the samples a
// batch is made of. Everything is a function of its seed.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <random>
#include <vector>

#include "apps/lib/sim/seeds.h"
#include "runtime/simulation.h"

namespace st {

struct BoidsTrajectories {
  int flocks = 0, steps = 0, boids = 0;
  std::vector<float> states;  // flocks x (steps + 1) x boids x 4: the start, then after each fine step
  size_t flock_size() const { return size_t(boids) * kAgentStateSize; }
  const float* state(int flock, int step) const {
    return states.data() + (size_t(flock) * (steps + 1) + size_t(step)) * flock_size();
  }
  float* state(int flock, int step) {
    return states.data() + (size_t(flock) * (steps + 1) + size_t(step)) * flock_size();
  }
};

// A flock at rest as released: positions 128·U[0.1, 1] − 64 (x scaled by 1.5 to the wider
// world), velocities U[−0.25, 0.25].
std::vector<float> random_flock(int boids, std::mt19937_64& rng);

// `flocks` random starts, each followed by `steps` fine steps of 1/120 s.
BoidsTrajectories simulate_fine_trajectories(const Simulator& simulator, int flocks, int steps, uint64_t seed,
                                             std::ostream* log = nullptr);

// P(m) ∝ decay^−m for m in [lo, hi].
class StepMultipliers {
 public:
  StepMultipliers(int lo, int hi, double decay);
  int lo() const { return lo_; }
  int hi() const { return hi_; }
  double probability(int m) const;  // 0 outside [lo, hi]
  int draw(std::mt19937_64& rng) const;

 private:
  int lo_, hi_;
  std::vector<double> cumulative_;
};

// One learning example: from the state at fine step `start` of `flock`, m fine steps ahead.
struct BoidsSample {
  int flock = 0, start = 0, m = 1;
};

// A random example of `data`: m by `multipliers`, then a flock, then a start m steps
// before the trajectory's end.
BoidsSample draw_sample(const BoidsTrajectories& data, const StepMultipliers& multipliers, std::mt19937_64& rng);

// A random permutation of the boids, the same for an example's input and target.
std::vector<int> random_boid_order(int boids, std::mt19937_64& rng);

// The sample's input state (permuted), and its target m fine steps later (permuted alike).
void gather_sample(const BoidsTrajectories& data, const BoidsSample& sample, const std::vector<int>& order,
                   float* input, float* target);

}  // namespace st
