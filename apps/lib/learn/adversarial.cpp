#include "apps/lib/learn/adversarial.h"

#include <stdexcept>

#include "apps/lib/learn/dataset.h"
#include "nn/concat.h"
#include "nn/loss.h"

namespace st {

AdversarialTerm::AdversarialTerm(const DenoiseConfig& config, long total_steps, int frames)
    : weight_(config.gan_weight), interval_(config.discriminator_interval) {
  if (config.tile_size < PatchGanDiscriminator::kReceptiveField)
    throw std::invalid_argument("--gan needs tiles of at least " +
                                std::to_string(PatchGanDiscriminator::kReceptiveField) +
                                " pixels (the discriminator's receptive field); these are " +
                                std::to_string(config.tile_size));
  if (interval_ < 1) throw std::invalid_argument("the discriminator interval must be positive");
  if (frames < 1) throw std::invalid_argument("a discriminator sees at least one frame");
  PatchGanConfig d;
  d.input_channels = 6 * frames;
  d.seed = derive_seed(config.seed, frames == 1 ? "discriminator" : "temporal-discriminator");
  net_ = std::make_unique<PatchGanDiscriminator>(d);
  AdamOptions options;
  options.learning_rate = config.learning_rate;
  const int interval = interval_;
  // Discriminator step t (1-based) falls on generator step (t - 1) · interval.
  options.schedule = [config, total_steps, interval](int64_t t, double) {
    return scheduled_learning_rate(config, long(t - 1) * interval, total_steps);
  };
  adam_ = std::make_unique<Adam>(net_->parameters(), options);
}

Tensor AdversarialTerm::condition_of(const Tensor& whitened_input, const std::vector<int>& colour_inputs, int margin) {
  const int T = whitened_input.h() - 2 * margin;
  Tensor c = Tensor::uninitialized(whitened_input.n(), int(colour_inputs.size()), T, T);
  for (int n = 0; n < c.n(); ++n)
    for (int k = 0; k < c.c(); ++k)
      for (int y = 0; y < T; ++y)
        for (int x = 0; x < T; ++x) c.at(n, k, y, x) = whitened_input.at(n, colour_inputs[size_t(k)], y + margin, x + margin);
  return c;
}

double AdversarialTerm::add_generator_term(const Tensor& condition, const Tensor& output, Tensor& grad_output) {
  const Tensor logits = net_->forward(concat_channels({&condition, &output}), true);
  LossResult fooled = bce_with_logits(logits, 1.0f);
  for (size_t i = 0; i < fooled.grad.size(); ++i) fooled.grad.data()[i] *= float(weight_);
  const Tensor grad_input = net_->backward(fooled.grad);
  const Tensor grad_image = split_channels(grad_input, {condition.c(), output.c()})[1];
  for (size_t i = 0; i < grad_output.size(); ++i) grad_output.data()[i] += grad_image.data()[i];
  net_->zero_grad();  // the generator's step does not train the discriminator
  return weight_ * fooled.value;
}

double AdversarialTerm::step(const Tensor& condition, const Tensor& real, const Tensor& fake, const Ranks& ranks,
                             double share_weight) {
  double loss = 0;
  for (const auto& [image, label] : {std::pair{&real, 1.0f}, std::pair{&fake, 0.0f}}) {
    const Tensor logits = net_->forward(concat_channels({&condition, image}), true);
    const LossResult ce = bce_with_logits(logits, label);
    net_->backward(ce.grad);
    loss += ce.value;
  }
  if (ranks.size() > 1) sum_gradients(ranks, net_->parameters(), share_weight, reduce_buffer_);
  adam_->step();
  adam_->zero_grad();
  return loss;
}

void AdversarialTerm::save(const std::string& path, const CheckpointMetadata& metadata) {
  save_checkpoint(path, *net_, adam_.get(), metadata);
}

CheckpointMetadata AdversarialTerm::load(const std::string& path) { return load_checkpoint(path, *net_, adam_.get()); }

}  // namespace st
