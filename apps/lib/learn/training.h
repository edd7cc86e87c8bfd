// The training run of `train` for every task of task.h (paper §4, docs/REPRODUCTION.md §18):
// on-the-fly 1-spp inputs, Adam, an L2 (+ 0.04 SSIM) loss (+ the conditional PatchGAN term of
// adversarial.h with --gan), a validation pass per epoch on the non-GAN loss, the best and
// last checkpoints (and the discriminator beside them), a CSV log and a loss plot.
//
// Restartable: started again with the same arguments on the same directory it resumes from
// last.ckpt (which holds the epoch count, Adam state and the whole loss history); the epoch
// a kill interrupts is redone, and because every random choice is keyed by (seed, epoch,
// step), the resumed run computes exactly what an uninterrupted one would. Every file in
// the directory is written atomically, so none is ever half-written.
#pragma once

#include <iosfwd>
#include <string>

#include "apps/lib/learn/denoise_config.h"

namespace st {

struct TrainRunOptions {
  int threads = 0;
  std::string cache_dir;      // references; "" = <out>/references
  long stop_after_steps = -1; // test hook: exit(kStoppedExitCode) abruptly after this many steps
  std::ostream* log = nullptr;
  // For train_shared (shared_training.h): layers 5–13 read from shared_in once the model is
  // loaded and written to shared_out before last.ckpt at the epoch's end; the optimiser's
  // moments zeroed at the start; the learning-rate schedule spread over planned_epochs (0:
  // config.epochs) while this call trains to config.epochs.
  std::string shared_in, shared_out;
  bool reset_optimizer_moments = false;
  int planned_epochs = 0;
};

inline constexpr int kStoppedExitCode = 99;

// Throws std::runtime_error on user errors (a directory holding a different run, a broken
// shader or settings file).
void train_denoiser(const DenoiseConfig& config, const std::string& out_dir, const TrainRunOptions& options);

}  // namespace st
