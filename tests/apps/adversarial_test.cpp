// The conditional PatchGAN term of training (apps/lib/learn/adversarial.h, paper §5.2): each
// player's step lowers its own loss on a fixed batch, the generator's gradient is that of its
// term, and a run with --gan checkpoints its discriminator and resumes to the very weights
// of an uninterrupted run.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <string>

#include "apps/lib/learn/adversarial.h"
#include "apps/lib/learn/model_dir.h"
#include "tests/apps/train_fixture.h"

namespace st {
namespace {

namespace fs = std::filesystem;
using namespace testing_train;

Tensor random_tensor(int n, int c, int h, int w, uint64_t seed, float lo = 0, float hi = 1) {
  Tensor t(n, c, h, w);
  std::mt19937 rng{uint32_t(seed)};
  std::uniform_real_distribution<float> u(lo, hi);
  for (size_t i = 0; i < t.size(); ++i) t.data()[i] = u(rng);
  return t;
}

DenoiseConfig gan_config() {
  DenoiseConfig c = tiny_config();
  c.tile_size = 40;  // at least the discriminator's receptive field
  c.gan_weight = 0.05;
  c.learning_rate = 1e-3;
  return c;
}

TEST(Adversarial, TheConditionIsTheWhitenedColourCroppedToTheTile) {
  const Tensor input = random_tensor(2, 5, 12, 12, 1, -1, 1);
  const Tensor c = AdversarialTerm::condition_of(input, {3, 0, 4}, 2);
  ASSERT_EQ(c.shape_string(), Tensor(2, 3, 8, 8).shape_string());
  EXPECT_EQ(c.at(1, 0, 0, 0), input.at(1, 3, 2, 2));
  EXPECT_EQ(c.at(0, 2, 7, 5), input.at(0, 4, 9, 7));
}

TEST(Adversarial, TheDiscriminatorsStepLowersItsLossOnAFixedBatch) {
  AdversarialTerm gan(gan_config(), 100);
  const Tensor condition = random_tensor(2, 3, 40, 40, 2, -1, 1), real = random_tensor(2, 3, 40, 40, 3),
               fake = random_tensor(2, 3, 40, 40, 4, 0.4f, 0.6f);
  const double first = gan.step(condition, real, fake, Ranks::world(), 1.0);
  double last = first;
  for (int i = 0; i < 4; ++i) last = gan.step(condition, real, fake, Ranks::world(), 1.0);
  EXPECT_GT(first, 1.0);  // about 2 ln 2 for an untrained discriminator
  EXPECT_LT(last, first);
}

TEST(Adversarial, TheGeneratorsGradientLowersItsTermAndMatchesFiniteDifferences) {
  DenoiseConfig config = gan_config();
  config.gan_weight = 1;
  AdversarialTerm gan(config, 100);
  const Tensor condition = random_tensor(2, 3, 40, 40, 5, -1, 1), real = random_tensor(2, 3, 40, 40, 6);
  Tensor output = random_tensor(2, 3, 40, 40, 7, 0.4f, 0.6f);
  for (int i = 0; i < 3; ++i) gan.step(condition, real, output, Ranks::world(), 1.0);  // a discriminator that tells them apart

  Tensor grad(2, 3, 40, 40);
  const double term = gan.add_generator_term(condition, output, grad);
  for (const Parameter* p : gan.network().parameters())
    for (size_t i = 0; i < p->grad.size(); ++i) ASSERT_EQ(p->grad.data()[i], 0.0f) << "discriminator gradient left";
  auto term_at = [&](const Tensor& o) {
    Tensor scratch(2, 3, 40, 40);
    return gan.add_generator_term(condition, o, scratch);
  };
  for (size_t i : {size_t(0), size_t(1234), size_t(5555), grad.size() - 1}) {
    const float h = 1e-2f;
    Tensor plus = output, minus = output;
    plus.data()[i] += h, minus.data()[i] -= h;
    const double numeric = (term_at(plus) - term_at(minus)) / (2 * h);
    // Loose: float sums over the patch logits and the batch-norm kinks limit central
    // differences; a wrong weight, sign or half of the discriminator's input fails by far.
    EXPECT_NEAR(grad.data()[i], numeric, 0.1 * std::abs(numeric) + 2e-5) << "element " << i;
  }
  Tensor stepped = output;
  for (size_t i = 0; i < stepped.size(); ++i) stepped.data()[i] -= 200.0f * grad.data()[i];
  EXPECT_LT(term_at(stepped), term);
}

TEST(Adversarial, SmallTilesAreRefused) {
  DenoiseConfig config = gan_config();
  config.tile_size = 32;
  try {
    AdversarialTerm gan(config, 10);
    ADD_FAILURE() << "a 32-pixel tile was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("at least 34 pixels"), std::string::npos) << e.what();
  }
}

TEST(Adversarial, ARunCheckpointsItsDiscriminatorAndResumesExactly) {
  const std::string straight = fresh_dir("gan_straight"), resumed = fresh_dir("gan_resumed");
  DenoiseConfig config = gan_config();
  config.discriminator_interval = 1;
  config.lr_schedule = "constant";  // the rate must not depend on the planned epochs
  config.warmup_steps = 0;
  config.epochs = 2;
  train_denoiser(config, straight, one_thread());
  EXPECT_TRUE(fs::exists(ModelDir{straight}.discriminator(2)));
  EXPECT_FALSE(fs::exists(ModelDir{straight}.discriminator(1)));  // only the latest is kept
  config.epochs = 1;
  train_denoiser(config, resumed, one_thread());
  config.epochs = 2;
  train_denoiser(config, resumed, one_thread());
  EXPECT_EQ(parameters_of(straight + "/last.ckpt"), parameters_of(resumed + "/last.ckpt"));

  // Without its discriminator a GAN run cannot go on.
  fs::remove(ModelDir{resumed}.discriminator(2));
  config.epochs = 3;
  EXPECT_THROW(train_denoiser(config, resumed, one_thread()), std::runtime_error);
  fs::remove_all(straight);
  fs::remove_all(resumed);
}

}  // namespace
}  // namespace st
