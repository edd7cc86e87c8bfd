#include "apps/lib/learn/temporal_training.h"

#include <chrono>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "apps/lib/learn/ranks.h"
#include "apps/lib/learn/task.h"
#include "apps/lib/learn/temporal.h"
#include "nn/concat.h"

namespace st {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// The first `items · per_item` of `frames` (each (1, 3, T, T)) as (items, 3 · per_item, T, T):
// item k holds frames k · per_item … k · per_item + per_item - 1 along the channels.
Tensor stack_frames(const std::vector<Tensor>& frames, int per_item) {
  const int items = int(frames.size()) / per_item;
  const Tensor& first = frames.front();
  Tensor out = Tensor::uninitialized(items, 3 * per_item, first.h(), first.w());
  for (int k = 0; k < items; ++k)
    for (int j = 0; j < per_item; ++j)
      for (int ch = 0; ch < 3; ++ch)
        std::copy_n(frames[size_t(k * per_item + j)].plane(0, ch), first.plane_size(), out.plane(k, 3 * j + ch));
  return out;
}

// The backward of stack_frames: adds weight × frame g's planes of `grad` into grads[g].
void add_unstacked(const Tensor& grad, int per_item, double weight, std::vector<Tensor>& grads) {
  for (int k = 0; k < grad.n(); ++k)
    for (int j = 0; j < per_item; ++j)
      for (int ch = 0; ch < 3; ++ch) {
        const float* from = grad.plane(k, 3 * j + ch);
        float* to = grads[size_t(k * per_item + j)].plane(0, ch);
        for (size_t i = 0; i < grad.plane_size(); ++i) to[i] += float(weight) * from[i];
      }
}

// The released temporal runs' test for a sequence too flat for the GAN (--check_gt_variance
// 1e-4): the mean over the colour channels of each channel's variance over all its frames.
bool nearly_constant(const std::vector<Tensor>& targets) {
  double variance = 0;
  for (int ch = 0; ch < 3; ++ch) {
    double sum = 0, squares = 0, count = 0;
    for (const Tensor& t : targets)
      for (size_t i = 0; i < t.plane_size(); ++i) {
        const double v = t.plane(0, ch)[i];
        sum += v, squares += v * v, count += 1;
      }
    const double mean = sum / count;
    variance += (squares / count - mean * mean) / 3;
  }
  return variance <= 1e-4;
}

}  // namespace

TemporalTrainer::TemporalTrainer(const DenoiseDataset& data, const DenoiseConfig& config, const ModelShape& shape,
                                 const WhiteningStats& stats, const PerceptualLoss* perceptual, long total_steps)
    : data_(data), config_(config), shape_(shape), stats_(stats), perceptual_(perceptual) {
  const int generated = config.temporal_frames - kTemporalHistory;
  if (generated < 1)
    throw std::invalid_argument("a temporal sequence needs more than its " + std::to_string(kTemporalHistory) +
                                " given frames");
  if (config.gan_weight > 0) {
    if (generated < kTemporalChunk)
      throw std::invalid_argument("the temporal GAN sees chunks of " + std::to_string(kTemporalChunk) +
                                  " generated frames: --temporal-frames must be at least " +
                                  std::to_string(kTemporalHistory + kTemporalChunk));
    temporal_ = std::make_unique<AdversarialTerm>(config, total_steps, kTemporalChunk);
    if (task_named(config.task).input_from_simplified) spatial_ = std::make_unique<AdversarialTerm>(config, total_steps);
  }
  const int window = config.tile_size + 2 * config.margin;
  input_ = Tensor(1, shape.layout.size(), window, window);
}

size_t TemporalTrainer::sequences(bool validation) const {
  const auto& tiles = validation ? data_.tiles().validation : data_.tiles().train;
  return tiles.size() / size_t(config_.temporal_frames);
}

void TemporalTrainer::render(bool validation, size_t index, uint64_t seed, Losses* times) {
  const auto start = Clock::now();
  data_.render_input(validation, index, seed, config_.features == FeatureSet::Trace, frame_);
  const auto whiten_start = Clock::now();
  fill_whitened(frame_, shape_.layout, stats_, input_, 0);
  if (times) {
    times->render_seconds += std::chrono::duration<double>(whiten_start - start).count();
    times->whiten_seconds += seconds_since(whiten_start);
  }
}

Tensor TemporalTrainer::reference(bool validation, size_t index) const {
  const int T = config_.tile_size;
  Tensor t = Tensor::uninitialized(1, 3, T, T);
  const std::vector<float>& ref = data_.reference(validation, index);
  std::copy(ref.begin(), ref.end(), t.data());
  return t;
}

TemporalTrainer::Losses TemporalTrainer::train_sequence(DenoiseNet& net, size_t sequence, uint64_t seed,
                                                        bool discriminators_learn, double weight) {
  Losses out;
  const int F = config_.temporal_frames, G = F - kTemporalHistory, T = config_.tile_size;
  std::vector<SeenFrame> seen(static_cast<size_t>(F));
  // Of the generated frames, in order:
  std::vector<Tensor> conditions, targets, predictions, grads;
  std::vector<DenoiseNet::Activations> kept;
  for (int f = 0; f < F; ++f) {
    const size_t index = sequence * size_t(F) + size_t(f);
    render(false, index, derive_seed(seed, "frame", uint64_t(f)), &out);
    seen[size_t(f)].colour = channels_of(input_, shape_.layout.colour_inputs);
    if (f < kTemporalHistory) {
      seen[size_t(f)].output = reference(false, index);
      continue;
    }
    const Tensor late = late_planes(seen[size_t(f) - 2], seen[size_t(f) - 1], config_.margin);
    Tensor y = net.forward(input_, &late);
    kept.push_back(net.take_activations());  // backward waits for the GAN's gradients
    targets.push_back(reference(false, index));
    LossResult loss = basic_loss(y, targets.back(), perceptual_);
    out.loss += loss.value / G;
    for (size_t i = 0; i < loss.grad.size(); ++i) loss.grad.data()[i] *= float(weight / G);
    grads.push_back(std::move(loss.grad));
    conditions.push_back(center_crop(seen[size_t(f)].colour, T, T));
    seen[size_t(f)].output = clipped_output(y);
    predictions.push_back(std::move(y));
  }
  if (temporal_ && !nearly_constant(targets)) {
    auto adversarial = [&](AdversarialTerm& d, int per_item) {
      const Tensor condition = stack_frames(conditions, per_item), fake = stack_frames(predictions, per_item);
      Tensor grad(fake.n(), fake.c(), fake.h(), fake.w());
      out.gan += d.add_generator_term(condition, fake, grad);
      add_unstacked(grad, per_item, weight, grads);
      if (discriminators_learn) {
        out.discriminator += d.step(condition, stack_frames(targets, per_item), fake, Ranks::world(), 1.0);
        ++out.discriminator_steps;
      }
    };
    adversarial(*temporal_, kTemporalChunk);
    if (spatial_) adversarial(*spatial_, 1);
  }
  for (size_t g = 0; g < kept.size(); ++g) {
    net.restore_activations(std::move(kept[g]));
    net.backward(grads[g]);
  }
  return out;
}

double TemporalTrainer::validation_loss(DenoiseNet& net, size_t sequence, uint64_t seed) {
  const int F = config_.temporal_frames, G = F - kTemporalHistory;
  std::vector<SeenFrame> seen(static_cast<size_t>(F));
  double loss = 0;
  for (int f = 0; f < F; ++f) {
    const size_t index = sequence * size_t(F) + size_t(f);
    render(true, index, derive_seed(seed, "frame", uint64_t(f)), nullptr);
    seen[size_t(f)].colour = channels_of(input_, shape_.layout.colour_inputs);
    const Tensor target = reference(true, index);
    if (f < kTemporalHistory) {
      seen[size_t(f)].output = target;
      continue;
    }
    const Tensor late = late_planes(seen[size_t(f) - 2], seen[size_t(f) - 1], config_.margin);
    const Tensor y = net.infer(input_, &late);
    loss += basic_loss(y, target, perceptual_).value / G;
    seen[size_t(f)].output = clipped_output(y);
  }
  return loss;
}

void TemporalTrainer::save(const ModelDir& dir, int epoch, const CheckpointMetadata& metadata) {
  if (temporal_) temporal_->save(dir.temporal_discriminator(epoch), metadata);
  if (spatial_) spatial_->save(dir.discriminator(epoch), metadata);
}

void TemporalTrainer::load(const ModelDir& dir, int epoch) {
  const std::pair<AdversarialTerm*, std::string> parts[] = {{temporal_.get(), dir.temporal_discriminator(epoch)},
                                                            {spatial_.get(), dir.discriminator(epoch)}};
  for (const auto& [d, path] : parts) {
    if (!d) continue;
    if (!std::filesystem::exists(path))
      throw std::runtime_error(dir.last() + " is of epoch " + std::to_string(epoch) + " but " + path +
                               ", its discriminator, is missing; train into another --out");
    d->load(path);
  }
}

void TemporalTrainer::remove(const ModelDir& dir, int epoch) {
  std::filesystem::remove(dir.temporal_discriminator(epoch));
  std::filesystem::remove(dir.discriminator(epoch));
}

}  // namespace st
