// train --task fluid (paper Appendix I; docs/REPRODUCTION.md §27): fine sequences, whitening
// statistics, then Adam on batches of random coarse steps with the released loss (the dye
// frames' mean squared error plus the end state's); each epoch ends with the validation loss
// over every validation_spacing-th frame of the validation sequences, and the best epoch's
// weights are kept (apps/lib/sim/simulation_training.h: the model directory, resume):
// restarted with the same arguments it resumes from last.ckpt, every random choice keyed by
// (seed, step).
#pragma once

#include <iosfwd>
#include <string>

#include "apps/lib/learn/training.h"
#include "apps/lib/sim/fluid_config.h"
#include "apps/lib/sim/fluid_data.h"

namespace st {

// Throws std::runtime_error for a directory that holds another run.
void train_fluid(const FluidConfig& config, const std::string& out_dir, const TrainRunOptions& options);

// The sequences of each split, regenerated from the data seed (what train and infer share).
enum class FluidSplit { Train, Validation, Test };
FluidSequences fluid_sequences(const FluidConfig& config, const Simulator& simulator, FluidSplit split,
                               std::ostream* log = nullptr);

}  // namespace st
