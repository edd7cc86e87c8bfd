// train --task boids (paper §5.4, Appendix E; docs/REPRODUCTION.md §25): fine trajectories,
// whitening statistics, then Adam on batches of random examples (a training flock, a start, a
// multiplier m drawn by P(m), the boids in a random order) with an L2 loss in the normalised
// state space; each epoch ends with the validation loss over every validation_spacing-th
// start and every m, weighted by P(m), and the best epoch's weights are kept.
//
// The model directory (apps/lib/learn/model_dir.h): config.json, whitening.txt, last.ckpt
// (weights, Adam, epoch and loss history), best.ckpt, log.csv and loss.png, each written
// atomically. Restarted with the same arguments it resumes from last.ckpt; every random
// choice is keyed by (seed, step), so the resumed run computes what an uninterrupted one would.
#pragma once

#include <string>

#include "apps/lib/learn/training.h"
#include "apps/lib/sim/boids_config.h"
#include "apps/lib/sim/boids_data.h"

namespace st {

// Throws std::runtime_error for a directory that holds another run.
void train_boids(const BoidsConfig& config, const std::string& out_dir, const TrainRunOptions& options);

// The trajectories of each split, regenerated from the data seed (what train and infer share).
enum class BoidsSplit { Train, Validation, Test };
BoidsTrajectories boids_trajectories(const BoidsConfig& config, const Simulator& simulator, BoidsSplit split,
                                     std::ostream* log = nullptr);

}  // namespace st
