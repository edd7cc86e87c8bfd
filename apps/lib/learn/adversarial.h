// The conditional PatchGAN term of a training run (paper §5.2, Appendix D; the discriminator
// is nn/discriminator.h). The discriminator sees the condition, the whitened 1-spp colour of
// the input cropped to the tile, next to an image: the target ("real") or the generator's
// output ("fake"). Its losses are sigmoid cross-entropies,
//   L_D = mean CE(D(c, real), 1) + mean CE(D(c, fake), 0),
// and the generator adds gan_weight · mean CE(D(c, output), 1) to its own loss. The
// discriminator takes an Adam step (the generator's rate and schedule) on every
// discriminator_interval-th generator step only, as the released implementation. The images
// may be a batch of several (B, 3, T, T) or, for the temporal discriminator, a batch of
// chunks of consecutive frames stacked along the channels (B, 3·frames, T, T).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "apps/lib/learn/denoise_config.h"
#include "apps/lib/learn/ranks.h"
#include "nn/adam.h"
#include "nn/checkpoint.h"
#include "nn/discriminator.h"

namespace st {

class AdversarialTerm {
 public:
  // total_steps: the generator's, for the learning-rate schedule. frames > 1: the temporal
  // discriminator of Appendix F, which sees `frames` consecutive frames, their conditions
  // first, then their images (3 frames: 18 channels). Throws std::invalid_argument when the
  // tiles are smaller than the discriminator's receptive field.
  AdversarialTerm(const DenoiseConfig& config, long total_steps, int frames = 1);

  // The condition of a batch: the colour channels `colour_inputs` of the whitened input
  // (N, C, T + 2 margin, T + 2 margin), cropped to the tile.
  static Tensor condition_of(const Tensor& whitened_input, const std::vector<int>& colour_inputs, int margin);

  // Adds d(gan_weight · mean CE(D(condition, output), 1))/d output to grad_output and returns
  // that term's value. Leaves the discriminator's gradients zero.
  double add_generator_term(const Tensor& condition, const Tensor& output, Tensor& grad_output);

  // Whether generator step `step` (0-based) is one on which the discriminator learns.
  bool learns_at(long step) const { return step % interval_ == 0; }
  // One discriminator step on this rank's share; the gradients are summed over the ranks
  // (share_weight: the share's part of the batch). Returns L_D of the share.
  double step(const Tensor& condition, const Tensor& real, const Tensor& fake, const Ranks& ranks,
              double share_weight);

  // The discriminator and its optimiser, to go on from (checkpoint.h; atomic write).
  void save(const std::string& path, const CheckpointMetadata& metadata);
  CheckpointMetadata load(const std::string& path);
  PatchGanDiscriminator& network() { return *net_; }

 private:
  double weight_;
  int interval_;
  std::unique_ptr<PatchGanDiscriminator> net_;
  std::unique_ptr<Adam> adam_;
  std::vector<float> reduce_buffer_;
};

}  // namespace st
