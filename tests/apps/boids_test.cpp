// The boids task (apps/lib/sim/): its data, model, training (with resume) and test.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include <nlohmann/json.hpp>

#include "apps/lib/atomic_file.h"
#include "apps/lib/learn/model_dir.h"
#include "apps/lib/sim/boids_evaluation.h"
#include "apps/lib/sim/boids_model.h"
#include "apps/lib/sim/boids_training.h"
#include "nn/adam.h"
#include "nn/checkpoint.h"
#include "nn/loss.h"
#include "train_fixture.h"

namespace st {
namespace {

using testing_train::fresh_dir;
using testing_train::kInfer;
using testing_train::kTrain;
using testing_train::run;

BoidsConfig tiny_config(const std::string& features = "trace") {
  BoidsConfig c = boids_preset("quick");
  c.program = SHADETRACE_SOURCE_DIR "/shaders/boids.glsl";
  c.features = features;
  return c;
}

std::string file_bytes(const std::string& path) { return read_file(path); }

// Every weight of a boids checkpoint of tiny_config()'s trace model, in parameter order.
std::vector<float> weights(const std::string& checkpoint) {
  BoidsModel model(tiny_config());
  load_checkpoint(checkpoint, model.net());
  std::vector<float> all;
  for (Parameter* p : model.net().parameters()) all.insert(all.end(), p->value.data(), p->value.data() + p->value.size());
  return all;
}

TEST(BoidsTest, StepMultipliersFollowTheirDistribution) {
  const StepMultipliers m(20, 64, 1.055);
  double total = 0;
  for (int k = 20; k <= 64; ++k) total += m.probability(k);
  EXPECT_NEAR(total, 1.0, 1e-12);
  EXPECT_NEAR(m.probability(21) / m.probability(20), 1 / 1.055, 1e-9);
  EXPECT_EQ(m.probability(19), 0);
  std::mt19937_64 rng(5);
  std::map<int, int> counts;
  const int draws = 200000;
  for (int i = 0; i < draws; ++i) ++counts[m.draw(rng)];
  EXPECT_EQ(counts.begin()->first, 20);
  EXPECT_EQ(counts.rbegin()->first, 64);
  for (int k : {20, 30, 64}) EXPECT_NEAR(double(counts[k]) / draws, m.probability(k), 0.004) << k;
}

TEST(BoidsTest, TrajectoriesAreAFunctionOfTheirSeedAndStartAsReleased) {
  BoidsModel model(tiny_config());
  const BoidsTrajectories a = simulate_fine_trajectories(model.simulator(), 3, 50, 7);
  const BoidsTrajectories b = simulate_fine_trajectories(model.simulator(), 3, 50, 7);
  const BoidsTrajectories c = simulate_fine_trajectories(model.simulator(), 3, 50, 8);
  EXPECT_EQ(a.states, b.states);
  EXPECT_NE(a.states, c.states);
  for (int f = 0; f < 3; ++f)
    for (int boid = 0; boid < 40; ++boid) {
      const float* s = a.state(f, 0) + boid * 4;
      EXPECT_GE(s[0], -76.8f - 1e-3f);
      EXPECT_LE(s[0], 96.0f);
      EXPECT_GE(s[1], -51.2f - 1e-3f);
      EXPECT_LE(s[1], 64.0f);
      EXPECT_LE(std::abs(s[2]), 0.25f);
      EXPECT_LE(std::abs(s[3]), 0.25f);
    }
  // Step k + 1 is a fine step of step k.
  std::vector<float> next;
  model.simulator().step(std::vector<float>(a.state(1, 10), a.state(1, 11)), std::vector<float>{boids_step_length(1)}, next);
  EXPECT_EQ(next, std::vector<float>(a.state(1, 11), a.state(1, 12)));
}

TEST(BoidsTest, FeaturesAreTheTraceThenTheCoarseOutputAndInputStates) {
  BoidsModel ours(tiny_config("trace"));
  BoidsModel io(tiny_config("io"));
  EXPECT_EQ(io.input_channels(), 8);
  EXPECT_EQ(size_t(ours.input_channels()), ours.simulator().trace_length() - ours.simulator().row_channels().size() + 8);
  const BoidsTrajectories data = simulate_fine_trajectories(ours.simulator(), 2, 80, 3);
  std::mt19937_64 rng(1);
  ours.set_whitening(ours.compute_whitening(data, rng));
  EXPECT_THROW(io.set_whitening(ours.whitening()), std::runtime_error);  // another channel count
  // Whitened coarse output in the channels before the last 4, the normalised targets' space.
  const std::vector<float> states(data.state(0, 5), data.state(0, 6));
  const BoidsModel::Step step = ours.coarse_step(states, {30});
  const Tensor normalised = ours.normalise(step.coarse, 1);
  const int next_channel = ours.input_channels() - 8;
  for (int b = 0; b < 40; ++b)
    for (int j = 0; j < 4; ++j) {
      const float z = normalised.data()[b * 4 + j];
      EXPECT_FLOAT_EQ(step.input.at(0, next_channel + j, 0, b), std::clamp(z, -2.0f, 2.0f));
    }
  const std::vector<float> back = ours.denormalise(normalised);
  for (size_t i = 0; i < back.size(); ++i) EXPECT_NEAR(back[i], step.coarse[i], 1e-3f * (1 + std::abs(step.coarse[i])));
}

TEST(BoidsTest, AdamStepsOnAFixedBatchLowerTheLossOfBothModels) {
  for (const char* features : {"trace", "io"}) {
    BoidsModel model(tiny_config(features));
    const BoidsTrajectories data = simulate_fine_trajectories(model.simulator(), 4, 100, 11);
    std::mt19937_64 rng(2);
    model.set_whitening(model.compute_whitening(data, rng));
    std::vector<float> states, targets(40 * 4);
    std::vector<int> m;
    for (int f = 0; f < 4; ++f) {
      std::vector<float> input(40 * 4);
      gather_sample(data, {f, 10 + f, 20 + 5 * f}, random_boid_order(40, rng), input.data(), targets.data());
      states.insert(states.end(), input.begin(), input.end());
      m.push_back(20 + 5 * f);
    }
    const BoidsModel::Step step = model.coarse_step(states, m);
    const Tensor target = model.normalise(step.coarse, 4);  // any fixed target will do
    Tensor shifted = target;
    for (size_t i = 0; i < shifted.size(); ++i) shifted.data()[i] += 0.05f * float(i % 7) - 0.15f;
    AdamOptions options;
    options.learning_rate = 1e-3;
    Adam adam(model.net().parameters(), options);
    double first = 0, last = 0;
    for (int i = 0; i < 30; ++i) {
      const LossResult loss = l2_loss(model.net().forward(step.input, true), shifted);
      model.net().backward(loss.grad);
      adam.step();
      adam.zero_grad();
      (i == 0 ? first : last) = loss.value;
    }
    EXPECT_LT(last, 0.5 * first) << features;
  }
}

TEST(BoidsTest, AKilledRunResumesToTheUninterruptedResult) {
  const std::string whole = fresh_dir("boids_whole"), killed = fresh_dir("boids_killed");
  const std::string args = " --task boids --preset quick --threads 1 --shader " SHADETRACE_SOURCE_DIR "/shaders/boids.glsl";
  ASSERT_EQ(run(kTrain + args + " --out " + whole + " 2>/dev/null"), 0);
  // Killed in the second epoch: last.ckpt holds the first.
  ASSERT_EQ(run(kTrain + args + " --out " + killed + " --stop-after-steps 30 2>/dev/null"), 99);
  ASSERT_TRUE(std::filesystem::exists(killed + "/last.ckpt"));
  ASSERT_EQ(run(kTrain + args + " --out " + killed + " 2>/dev/null"), 0);
  EXPECT_TRUE(file_bytes(whole + "/whitening.txt") == file_bytes(killed + "/whitening.txt"));
  for (const char* f : {"/best.ckpt", "/last.ckpt"})
    EXPECT_TRUE(weights(whole + f) == weights(killed + f)) << f;
  // Finished and without last.ckpt (as experiments/boids/run.sh leaves it): not trained again.
  std::filesystem::remove(whole + "/last.ckpt");
  const std::vector<float> before = weights(whole + "/best.ckpt");
  ASSERT_EQ(run(kTrain + args + " --out " + whole + " 2>/dev/null"), 0);
  EXPECT_FALSE(std::filesystem::exists(whole + "/last.ckpt"));
  EXPECT_TRUE(weights(whole + "/best.ckpt") == before);
  // Another run in the same directory is refused, with the reason.
  EXPECT_NE(run(kTrain + args + " --out " + whole + " --seed 9 2> " + killed + "/err.txt"), 0);
  EXPECT_NE(file_bytes(killed + "/err.txt").find("another boids run"), std::string::npos);
  std::filesystem::remove_all(whole);
  std::filesystem::remove_all(killed);
}

TEST(BoidsTest, TheTestScoresTheCoarseStepAndEachModelOnTheSameStarts) {
  const std::string ours = fresh_dir("boids_ours"), io = fresh_dir("boids_io"), other = fresh_dir("boids_other");
  TrainRunOptions options;
  options.threads = 1;
  train_boids(tiny_config("trace"), ours, options);
  train_boids(tiny_config("io"), io, options);
  const BoidsReport report = evaluate_boids({ours, io}, 1, nullptr);
  ASSERT_EQ(report.methods.size(), 3u);
  EXPECT_EQ(report.methods[0].name, "coarse");
  EXPECT_EQ(report.methods[1].name, "ours s1");
  EXPECT_EQ(report.methods[2].name, "I/O s1");
  const BoidsConfig c = tiny_config();
  for (const BoidsMethodScores& m : report.methods) {
    ASSERT_EQ(m.single_step.size(), size_t(c.test_m_max));
    ASSERT_EQ(m.rollout.size(), size_t(c.rollout_steps));
    EXPECT_EQ(m.path.size(), size_t(c.rollout_steps + 1) * 40 * 2);
    for (double e : m.single_step) EXPECT_TRUE(std::isfinite(e));
  }
  EXPECT_EQ(report.methods[0].single_step[0], 0.0);  // a coarse step of m = 1 is the fine step
  EXPECT_GT(report.methods[0].single_step.back(), report.methods[0].single_step[1]);
  const std::string out = fresh_dir("boids_report");
  write_boids_report(report, out);
  for (const char* f : {"/single_step.csv", "/rollout.csv", "/summary.md", "/error_by_step.png", "/rollout.png"})
    EXPECT_TRUE(std::filesystem::exists(out + f)) << f;
  // Models of other data are not compared.
  BoidsConfig shifted = tiny_config("io");
  shifted.data_seed = 2;
  train_boids(shifted, other, options);
  EXPECT_THROW(evaluate_boids({ours, other}, 1, nullptr), std::runtime_error);
  // infer runs the same test; a corrupt checkpoint is an error naming the file.
  EXPECT_EQ(run(kInfer + " --model " + ours + " --compare " + io + " --report " + out + "/cli --threads 1 > /dev/null 2>&1"), 0);
  EXPECT_TRUE(std::filesystem::exists(out + "/cli/summary.md"));
  std::filesystem::resize_file(ours + "/best.ckpt", 100);
  EXPECT_NE(run(kInfer + " --model " + ours + " --report " + out + "/bad 2> " + out + "/err.txt"), 0);
  EXPECT_NE(file_bytes(out + "/err.txt").find("best.ckpt"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(out + "/bad/summary.md"));
  for (const std::string& d : {ours, io, other, out}) std::filesystem::remove_all(d);
}

}  // namespace
}  // namespace st
