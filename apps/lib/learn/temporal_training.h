// One step of a temporal model (paper Appendix F; docs/REPRODUCTION.md §26) on a sequence of
// DenoiseConfig::temporal_frames frames of one tile (temporal.h): frames 0 and 1 are given
// (their outputs are the references), frames 2… are generated one after another, each from
// its own input and the two frames before it, with the gradient stopped between frames. The
// loss is the mean over the generated frames of the basic loss (L2, + 0.04 SSIM), plus with
// gan_weight > 0 the temporal PatchGAN term on non-overlapping 3-frame chunks (and for a
// simplified shader the spatial one on every generated frame, as the released runs). As the
// released temporal runs, the GAN terms are dropped for a sequence whose references are
// nearly constant (mean per-channel variance ≤ 1e-4). train_denoiser (training.h) runs it.
#pragma once

#include <memory>

#include "apps/lib/learn/adversarial.h"
#include "apps/lib/learn/dataset.h"
#include "apps/lib/learn/denoise_model.h"
#include "apps/lib/learn/model_dir.h"
#include "nn/loss.h"
#include "nn/model.h"

namespace st {

class TemporalTrainer {
 public:
  // The dataset's tiles are sequence_tiles(…, config.temporal_frames). total_steps: the
  // generator's, for the discriminators' learning-rate schedule. Throws std::invalid_argument
  // when the GAN's chunks do not fit the sequence.
  TemporalTrainer(const DenoiseDataset& data, const DenoiseConfig& config, const ModelShape& shape,
                  const WhiteningStats& stats, const PerceptualLoss* perceptual, long total_steps);

  size_t sequences(bool validation) const;

  struct Losses {
    double loss = 0;           // the basic loss, mean over the generated frames
    double gan = 0;            // the GAN terms (0 when there are none or they were dropped)
    double discriminator = 0;  // L_D of the discriminator steps taken
    int discriminator_steps = 0;
    double render_seconds = 0, whiten_seconds = 0;
  };
  // Training sequence `sequence`, its inputs' noise keyed by `seed`: adds weight × the
  // gradient of its loss to the network's parameter gradients; the discriminators take their
  // step when `discriminators_learn`.
  Losses train_sequence(DenoiseNet& net, size_t sequence, uint64_t seed, bool discriminators_learn, double weight);
  // The basic loss of validation sequence `sequence`, mean over its generated frames.
  double validation_loss(DenoiseNet& net, size_t sequence, uint64_t seed);

  bool has_discriminators() const { return bool(temporal_); }
  // The discriminators after `epoch`, beside last.ckpt (ModelDir); load throws naming a
  // missing file.
  void save(const ModelDir& dir, int epoch, const CheckpointMetadata& metadata);
  void load(const ModelDir& dir, int epoch);
  void remove(const ModelDir& dir, int epoch);

 private:
  // Renders frame `index` of the split and whitens it into input_ (1, N, T + 2m, T + 2m).
  void render(bool validation, size_t index, uint64_t seed, Losses* times);
  Tensor reference(bool validation, size_t index) const;  // (1, 3, T, T)

  const DenoiseDataset& data_;
  const DenoiseConfig config_;
  const ModelShape& shape_;
  const WhiteningStats& stats_;
  const PerceptualLoss* perceptual_;
  std::unique_ptr<AdversarialTerm> temporal_, spatial_;
  Tensor input_;
  Frame frame_;  // reused by every render: the trace planes are allocated once
};

}  // namespace st
