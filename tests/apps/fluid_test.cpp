// The fluid task (paper Appendix I; apps/lib/sim/fluid_*): the program, its data, the model,
// training (with resume) and the test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "apps/lib/atomic_file.h"
#include "apps/lib/load_shader.h"
#include "apps/lib/sim/fluid_evaluation.h"
#include "apps/lib/sim/fluid_model.h"
#include "apps/lib/sim/fluid_training.h"
#include "nn/adam.h"
#include "nn/checkpoint.h"
#include "train_fixture.h"

namespace st {
namespace {

using testing_train::fresh_dir;
using testing_train::kInfer;
using testing_train::kTrain;
using testing_train::run;

FluidConfig tiny_config(const std::string& features = "trace") {
  FluidConfig c = fluid_preset("quick");
  c.program = SHADETRACE_SOURCE_DIR "/shaders/fluid.glsl";
  c.features = features;
  return c;
}

std::vector<float> weights(const std::string& checkpoint) {
  FluidModel model(tiny_config());
  load_checkpoint(checkpoint, model.net());
  std::vector<float> all;
  for (Parameter* p : model.net().parameters()) all.insert(all.end(), p->value.data(), p->value.data() + p->value.size());
  return all;
}

TEST(FluidTest, TheFineSimulationIsAFunctionOfItsSeedAndStaysBounded) {
  const FluidConfig c = tiny_config();
  const FluidModel model(c, 1);
  const FluidSequences a = simulate_fluid(model.simulator(), c.grid, 2, 150, 10, 7);
  const FluidSequences b = simulate_fluid(model.simulator(), c.grid, 2, 150, 10, 7);
  const FluidSequences other = simulate_fluid(model.simulator(), c.grid, 2, 150, 10, 8);
  EXPECT_EQ(a.frame(1, 9).dye, b.frame(1, 9).dye);
  EXPECT_NE(a.frame(1, 9).dye, other.frame(1, 9).dye);
  EXPECT_NE(a.frame(0, 9).fluid, a.frame(1, 9).fluid);  // each sequence starts on its own
  double speed = 0;
  for (const FluidFrame& f : a.frame_data) {
    for (size_t i = 0; i < f.fluid.size(); i += 4) {
      ASSERT_TRUE(std::isfinite(f.fluid[i]) && std::isfinite(f.fluid[i + 3]));
      EXPECT_LE(std::hypot(f.fluid[i], f.fluid[i + 1]), 2.0f + 1e-5f);  // kMaxSpeed
      EXPECT_TRUE(f.fluid[i + 2] >= 0.5f && f.fluid[i + 2] <= 2.0f);   // the density's clamp
      speed = std::max(speed, double(std::hypot(f.fluid[i], f.fluid[i + 1])));
    }
    for (size_t i = 0; i < f.dye.size(); i += 4)
      for (int j = 0; j < 3; ++j) ASSERT_TRUE(f.dye[i + j] >= 0.0f && f.dye[i + j] <= 1.0f) << f.dye[i + j];
  }
  EXPECT_GT(speed, 0.05);  // the jets keep it moving
  // A coarse step of one frame is the fine step.
  const FluidFrame coarse = fluid_step(model.simulator(), a.frame(0, 3), a.time(0, 3), 1);
  EXPECT_EQ(coarse.fluid, a.frame(0, 4).fluid);
  EXPECT_EQ(coarse.dye, a.frame(0, 4).dye);
  // A longer coarse step lands elsewhere than the fine steps it spans.
  const FluidFrame ten = fluid_step(model.simulator(), a.frame(0, 0), a.time(0, 0), 9);
  EXPECT_NE(ten.dye, a.frame(0, 9).dye);
}

TEST(FluidTest, InputsAreTheTraceThenTheStatesAndAnUntrainedModelIsTheBase) {
  FluidModel ours(tiny_config("trace"), 1), io(tiny_config("io"), 1);
  EXPECT_EQ(io.input_channels(), 14);
  EXPECT_EQ(ours.input_channels(), int(ours.simulator().trace_length()) + 14);
  EXPECT_GT(io.net().config().first_width, 48);  // width-matched to ours
  const FluidConfig c = tiny_config();
  const FluidSequences data = fluid_sequences(c, ours.simulator(), FluidSplit::Train);
  std::mt19937_64 rng(3);
  ours.set_whitening(ours.compute_whitening(data, rng));
  const std::vector<FluidSample> samples = {{0, 0}, {1, 5}};
  const FluidModel::Step step = ours.coarse_step(data, samples);
  EXPECT_EQ(step.input.shape_string(), Tensor(2, ours.input_channels(), c.grid + 32, c.grid + 32).shape_string());
  EXPECT_EQ(step.base.c(), 3 * c.substeps + 4);
  const Tensor prediction = ours.predict(step);
  for (size_t i = 0; i < prediction.size(); ++i) ASSERT_EQ(prediction.data()[i], step.base.data()[i]);
  // The base's last dye frame is the coarse step's dye; its first is close to the start's.
  const FluidFrame coarse = fluid_step(ours.simulator(), data.frame(0, 0), data.time(0, 0), c.substeps);
  const size_t cells = size_t(c.grid) * c.grid;
  for (int j = 0; j < 3; ++j)
    EXPECT_FLOAT_EQ(step.base.plane(0, 3 * (c.substeps - 1) + j)[5], coarse.dye[5 * 4 + j]);
  // The margins wrap around the torus: input row 0 is grid row grid - 16 (mod grid).
  const int padded = c.grid + 32, channel = ours.input_channels() - 1;  // the start's blue dye
  const float* plane = step.input.plane(0, channel);
  const int wrapped_row = ((0 - 16) % c.grid + c.grid) % c.grid;
  EXPECT_EQ(plane[0], plane[size_t(16 + wrapped_row) * padded + 16 + wrapped_row]);
  EXPECT_EQ(cells, size_t(step.base.h()) * step.base.w());
  // A grid smaller than the margin wraps around it more than once.
  FluidConfig small = c;
  small.grid = 6;
  FluidModel tiny(small, 1);
  const FluidSequences tiny_data = simulate_fluid(tiny.simulator(), 6, 1, 0, 12, 4);
  std::mt19937_64 tiny_rng(3);
  tiny.set_whitening(tiny.compute_whitening(tiny_data, tiny_rng));
  const FluidModel::Step tiny_step = tiny.coarse_step(tiny_data, {{0, 0}});
  const float* p = tiny_step.input.plane(0, tiny.input_channels() - 1);
  const int side = 6 + 32;
  for (int r = 0; r < side; ++r)
    for (int col = 0; col < side; ++col) ASSERT_EQ(p[size_t(r) * side + col], p[size_t(r % 6) * side + col % 6]);
}

TEST(FluidTest, AdamStepsOnAFixedBatchLowerTheLossOfBothModels) {
  for (const char* features : {"trace", "io"}) {
    FluidModel model(tiny_config(features), 1);
    const FluidConfig& c = model.config();
    const FluidSequences data = fluid_sequences(c, model.simulator(), FluidSplit::Train);
    std::mt19937_64 rng(3);
    model.set_whitening(model.compute_whitening(data, rng));
    const std::vector<FluidSample> batch = {{0, 2}, {1, 7}};
    const FluidModel::Step step = model.coarse_step(data, batch);
    const Tensor target = model.target(data, batch);
    AdamOptions o;
    o.learning_rate = 1e-3;
    Adam adam(model.net().parameters(), o);
    double first = 0, last = 0;
    for (int i = 0; i < 12; ++i) {
      Tensor p = model.net().forward(step.input);
      for (size_t v = 0; v < p.size(); ++v) p.data()[v] += step.base.data()[v];
      const FluidLoss loss = fluid_loss(p, target, c.substeps);
      ASSERT_TRUE(std::isfinite(loss.value));
      EXPECT_NEAR(loss.value, loss.dye + loss.state, 1e-12);
      if (i == 0) first = loss.value;
      last = loss.value;
      model.net().backward(loss.grad);
      adam.step();
      adam.zero_grad();
    }
    EXPECT_LT(last, 0.9 * first) << features;
  }
}

TEST(FluidTest, AKilledRunResumesToTheUninterruptedResultAndTheTestComparesModels) {
  const std::string whole = fresh_dir("fluid_whole"), killed = fresh_dir("fluid_killed"), io = fresh_dir("fluid_io");
  const std::string args = " --task fluid --preset quick --threads 1 --shader " SHADETRACE_SOURCE_DIR "/shaders/fluid.glsl";
  ASSERT_EQ(run(kTrain + args + " --out " + whole + " 2>/dev/null"), 0);
  ASSERT_EQ(run(kTrain + args + " --out " + killed + " --stop-after-steps 6 2>/dev/null"), 99);
  ASSERT_TRUE(std::filesystem::exists(killed + "/last.ckpt"));
  ASSERT_EQ(run(kTrain + args + " --out " + killed + " 2>/dev/null"), 0);
  EXPECT_TRUE(read_file(whole + "/whitening.txt") == read_file(killed + "/whitening.txt"));
  for (const char* f : {"/best.ckpt", "/last.ckpt"}) EXPECT_TRUE(weights(whole + f) == weights(killed + f)) << f;
  EXPECT_NE(run(kTrain + args + " --out " + whole + " --seed 9 2> " + killed + "/err.txt"), 0);
  EXPECT_NE(read_file(killed + "/err.txt").find("another fluid run"), std::string::npos);
  EXPECT_NE(run(kTrain + " --task fluid --preset paper --out " + killed + "/p 2> " + killed + "/err.txt"), 0);
  EXPECT_NE(read_file(killed + "/err.txt").find("quick, cpu"), std::string::npos);

  ASSERT_EQ(run(kTrain + args + " --features io --out " + io + " 2>/dev/null"), 0);
  const FluidReport report = evaluate_fluid({whole, io}, 1, nullptr);
  ASSERT_EQ(report.methods.size(), 3u);
  EXPECT_EQ(report.methods[0].name, "coarse");
  EXPECT_EQ(report.methods[1].name, "ours s1");
  EXPECT_EQ(report.methods[2].name, "I/O s1");
  for (const FluidMethodScores& m : report.methods) {
    EXPECT_EQ(m.sample_loss.size(), size_t(report.samples));
    EXPECT_EQ(m.dye_mse_by_frame.size(), size_t(report.substeps));
    EXPECT_TRUE(std::isfinite(m.loss) && m.loss > 0) << m.name;
    EXPECT_TRUE(m.flip > 0 && m.flip < 1) << m.name;
  }
  // The coarse step's dye is blended towards its end: its error grows over the frames less
  // than linearly from none, but is not zero at the first.
  EXPECT_GT(report.methods[0].dye_mse_by_frame.back(), 0.0);
  const std::string out = fresh_dir("fluid_report");
  ASSERT_EQ(run(kInfer + " --model " + whole + " --compare " + io + " --report " + out + " --threads 1 > /dev/null 2>&1"), 0);
  for (const char* f : {"/scores.csv", "/dye_mse_by_frame.csv", "/summary.md", "/comparison.png"})
    EXPECT_TRUE(std::filesystem::exists(out + f)) << f;
  EXPECT_NE(read_file(out + "/summary.md").find("| ours s1 |"), std::string::npos);
  // Models of other data are not compared; a corrupt checkpoint is an error naming the file.
  FluidConfig shifted = tiny_config("io");
  shifted.data_seed = 2;
  const std::string other = fresh_dir("fluid_other");
  TrainRunOptions options;
  options.threads = 1;
  train_fluid(shifted, other, options);
  EXPECT_THROW(evaluate_fluid({whole, other}, 1, nullptr), std::runtime_error);
  std::filesystem::resize_file(whole + "/best.ckpt", 100);
  EXPECT_NE(run(kInfer + " --model " + whole + " --report " + out + "/bad 2> " + out + "/err.txt"), 0);
  EXPECT_NE(read_file(out + "/err.txt").find("best.ckpt"), std::string::npos);
  for (const std::string& d : {whole, killed, io, other, out}) std::filesystem::remove_all(d);
}

}  // namespace
}  // namespace st
