// Taylor feature importance (paper §6.1) and its file: the score is the derivative of the
// loss along "scale channel l", tiling does not change it, and a file that `infer
// --importance` writes makes `--trace ranked:FILE` choose the channels with the highest scores.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <random>
#include <sstream>
#include <string>

#include "apps/lib/atomic_file.h"
#include "apps/lib/learn/evaluation.h"
#include "apps/lib/learn/importance.h"
#include "apps/lib/learn/importance_command.h"
#include "apps/lib/learn/importance_file.h"
#include "apps/lib/learn/training.h"
#include "apps/lib/load_shader.h"
#include "compiler/passes/pipeline.h"
#include "compiler/passes/subsample.h"
#include "compiler/trace_manifest.h"
#include "nn/loss.h"
#include "tests/apps/train_fixture.h"

namespace st {
namespace {

namespace fs = std::filesystem;
using testing_train::fresh_dir;
using testing_train::kInfer;
using testing_train::kShader;
using testing_train::kTrain;
using testing_train::one_thread;
using testing_train::run;


Tensor random_tensor(int n, int c, int h, int w, unsigned seed, float lo, float hi) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(lo, hi);
  Tensor t(n, c, h, w);
  for (size_t i = 0; i < t.size(); ++i) t.data()[i] = u(rng);
  return t;
}

// The reference initialisation plus small noise, with positive inputs: pre-activations stay
// away from the leaky-ReLU kink, so the loss is smooth along the directions tested.
DenoiseNet tiny_net() {
  DenoiseNetConfig c;
  c.input_channels = 5;
  c.first_width = 6;
  c.width = 6;
  c.colour_inputs = {0, 1, 2};
  DenoiseNet net(c);
  unsigned seed = 11;
  for (Parameter* p : net.parameters()) {
    const Tensor noise = random_tensor(p->value.n(), p->value.c(), p->value.h(), p->value.w(), seed++, -1, 1);
    for (size_t i = 0; i < p->value.size(); ++i) p->value.data()[i] += 0.01f * noise.data()[i];
  }
  return net;
}

TEST(ImageImportanceTest, IsTheDerivativeOfTheLossAlongScalingTheChannel) {
  DenoiseNet net = tiny_net();
  const Tensor z = random_tensor(1, 5, 42, 45, 3, 0.3f, 1.0f);
  const Tensor target = random_tensor(1, 3, net.output_size(42), net.output_size(45), 4, 0.0f, 1.0f);
  const ImageImportance whole = image_importance(net, z, target, 1000);
  ASSERT_EQ(whole.signed_scores.size(), 5u);
  EXPECT_NEAR(whole.loss, l2_loss(net.infer(z), target).value, 1e-6);
  // d/da L(z with channel l times (1 + a)) at a = 0 is the sum over pixels of dL/dz_l z_l.
  const double eps = 1e-2, pixels = 42.0 * 45.0;
  double largest = 0;
  for (double s : whole.signed_scores) largest = std::max(largest, std::abs(s));
  ASSERT_GT(largest, 0);
  for (int l = 0; l < 5; ++l) {
    auto loss_scaled = [&](double a) {
      Tensor x = z;
      for (size_t i = 0; i < x.plane_size(); ++i) x.plane(0, l)[i] = float(x.plane(0, l)[i] * (1 + a));
      return l2_loss(net.infer(x), target).value;
    };
    const double derivative = (loss_scaled(eps) - loss_scaled(-eps)) / (2 * eps);
    EXPECT_NEAR(whole.signed_scores[size_t(l)] * pixels, derivative, 2e-3 * largest * pixels + 1e-7) << "channel " << l;
  }
  // Tiles (here 4 x 4 output pixels, with partial ones at the edges) give the same scores.
  const ImageImportance tiled = image_importance(net, z, target, 4);
  EXPECT_NEAR(tiled.loss, whole.loss, 1e-6 * whole.loss);
  for (int l = 0; l < 5; ++l)
    EXPECT_NEAR(tiled.signed_scores[size_t(l)], whole.signed_scores[size_t(l)], 1e-4 * largest) << "channel " << l;
  EXPECT_THROW(image_importance(net, z, random_tensor(1, 3, 5, 5, 1, 0, 1)), std::invalid_argument);
}

TEST(TaylorImportanceTest, AveragesTheAbsoluteValuesOverImages) {
  TaylorImportance t;
  t.add({{1.0, -2.0, 0.0}, 0});
  t.add({{-3.0, 2.0, 0.5}, 0});
  EXPECT_EQ(t.images(), 2);
  EXPECT_EQ(t.theta(), (std::vector<double>{2.0, 2.0, 0.25}));
  EXPECT_THROW(t.add({{1.0}, 0}), std::invalid_argument);
}

DenoiseConfig tiny_config(FeatureSet features, const std::string& strategy) {
  DenoiseConfig c = testing_train::tiny_config(features);
  c.test_reference_spp = 4;
  c.test_similar = 2;
  c.trace_strategy = strategy;
  return c;
}

// The channels of the trace list the file indexes, named as the file's comments name them.
std::vector<std::string> subsample_input_manifest(const DenoiseScene& scene) {
  Program p = scene.program;
  p.trace = scene.subsample_input;
  std::vector<std::string> lines;
  for (const TraceChannel& c : trace_manifest(p))
    lines.push_back(c.source + " " + (c.variable.empty() ? "(" + c.op + ")" : c.variable) +
                    (c.loop >= 0 ? " it " + std::to_string(c.iteration) : ""));
  return lines;
}



TEST(ImportanceFileTest, WrittenByInferItMakesRankedChooseTheHighestScores) {
  const std::string dir = fresh_dir("ranked"), file = dir + "_out/scores.txt";
  train_denoiser(tiny_config(FeatureSet::Trace, "full"), dir, one_thread());
  fs::create_directories(dir + "_out");
  InferOptions o;
  o.model = dir;
  o.threads = 1;
  o.importance = file;
  o.importance_top = 8;
  ASSERT_EQ(run_importance(o), 0);  // both similar test images
  ASSERT_TRUE(fs::exists(file));
  EXPECT_TRUE(fs::exists(dir + "_out/scores.png"));
  const std::string text = read_file(file);
  EXPECT_NE(text.find("2 test image(s): similar 0, similar 1"), std::string::npos) << text;

  const LoadedDenoiser model(dir, "", 1);
  const DenoiseScene& scene = model.scene();
  const size_t length = scene.subsample_input.size();
  ASSERT_EQ(scene.program.trace.size(), length);  // a full-trace model scores every channel
  const std::vector<double> scores = read_importance_file(file, length);
  for (double s : scores) ASSERT_TRUE(std::isfinite(s) && s >= 0);
  // Each line's comment names the channel at its index, highest score first.
  const std::vector<std::string> names = subsample_input_manifest(scene);
  std::istringstream lines(text);
  size_t entries = 0;
  double previous = INFINITY;
  for (std::string line; std::getline(lines, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    size_t index = 0;
    double score = 0;
    fields >> index >> score;
    ASSERT_LT(index, names.size()) << line;
    EXPECT_EQ(line.substr(line.find("  # ") + 4), names[index]) << line;
    EXPECT_LE(score, previous) << line;
    previous = score;
    ++entries;
  }
  EXPECT_EQ(entries, length);

  const Program compiled = load_shader(kShader).program;
  for (const bool keep_outputs : {false, true})
    for (const size_t target : {size_t(1), size_t(3), length / 2}) {
      SCOPED_TRACE("target " + std::to_string(target) + (keep_outputs ? ", outputs kept" : ""));
      Program p = compiled;
      TracePipelineOptions po;
      po.strategy = "ranked:" + file;
      po.target = int(target);
      po.keep_outputs = keep_outputs;
      run_trace_passes(p, po);
      std::vector<size_t> chosen;
      for (NodeId id : p.trace)
        chosen.push_back(size_t(std::find(scene.subsample_input.begin(), scene.subsample_input.end(), id) -
                                scene.subsample_input.begin()));
      // The expectation: outputs (when kept) plus the highest scores among the rest.
      std::vector<size_t> expected, order(length);
      std::vector<bool> is_output(length, false);
      if (keep_outputs)
        for (const Output& out : compiled.outputs)
          for (NodeId id : out.components)
            if (const auto it = std::find(scene.subsample_input.begin(), scene.subsample_input.end(), id);
                it != scene.subsample_input.end())
              is_output[size_t(it - scene.subsample_input.begin())] = true;
      std::iota(order.begin(), order.end(), size_t{0});
      std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return scores[a] > scores[b]; });
      size_t outputs = 0;
      for (size_t i = 0; i < length; ++i)
        if (is_output[i]) expected.push_back(i), ++outputs;
      for (size_t i : order)
        if (!is_output[i] && expected.size() < std::max(target, outputs)) expected.push_back(i);
      std::sort(expected.begin(), expected.end());
      EXPECT_EQ(chosen, expected);
      if (!keep_outputs) {
        EXPECT_EQ(chosen.size(), target);
      }
    }
  fs::remove_all(dir);
  fs::remove_all(dir + "_out");
}

// A model trained on a subsampled trace scores the channels it saw, at the positions in the
// subsample input they came from; emulation (wrapping selects) does not move them.
TEST(ImportanceFileTest, ASubsampledModelIndexesItsChannelsWhereTheyCameFrom) {
  for (const bool emulate : {false, true}) {
    SCOPED_TRACE(emulate ? "emulated" : "plain");
    TraceChoice choice;
    choice.strategy = "uniform";
    choice.target = 6;
    choice.emulate_branches = emulate;
    const DenoiseScene scene = load_denoise_scene(kShader, choice);
    ASSERT_LT(scene.program.trace.size(), scene.subsample_input.size());
    const FeatureLayout layout = make_feature_layout(scene.program, FeatureSet::Trace, scene.aux_names, scene.settings.aux);
    std::vector<double> theta(size_t(layout.size()));
    for (size_t i = 0; i < theta.size(); ++i) theta[i] = double((i * 7) % 5) + 0.1 * double(i);
    const std::vector<ScoredChannel> channels = scored_channels(scene, layout, theta);
    const std::vector<std::string> names = subsample_input_manifest(scene);
    size_t listed = 0;
    for (size_t i = 1; i < channels.size(); ++i) EXPECT_GE(channels[i - 1].score, channels[i].score);
    for (const ScoredChannel& c : channels) {
      if (layout.channels[size_t(c.input)].kind != FeatureSource::Kind::Trace) continue;
      ASSERT_GE(c.trace_index, 0) << c.label();
      EXPECT_EQ(names[size_t(c.trace_index)], c.description());
      ++listed;
    }
    EXPECT_EQ(listed, scene.program.trace.size());
    // The file lists exactly those, and the reader takes it for the whole subsample input.
    const std::string path = fresh_dir(emulate ? "sub_e" : "sub") + ".txt";
    write_file_atomic(path, format_importance_file(scene, channels, {"test"}));
    const std::vector<double> scores = read_importance_file(path, scene.subsample_input.size());
    size_t finite = 0;
    for (double s : scores) finite += std::isfinite(s);
    EXPECT_EQ(finite, listed);
    fs::remove(path);
  }
}

TEST(ImportanceFileTest, ChartLabelsNameTheSourceLine) {
  ScoredChannel c;
  c.source = "/some/where/shaders/mandelbrot.glsl:12:5";
  c.variable = "z.x";
  c.iteration = 3;
  EXPECT_EQ(c.label(), "mandelbrot.glsl:12:5 z.x it 3");
  EXPECT_EQ(c.description(), "/some/where/shaders/mandelbrot.glsl:12:5 z.x it 3");
  ScoredChannel unnamed = c;
  unnamed.variable = "";
  unnamed.op = "Mul";
  unnamed.iteration = -1;
  EXPECT_EQ(unnamed.label(), "mandelbrot.glsl:12:5 (Mul)");
  ScoredChannel j;
  j.variable = "jitter.n1";
  EXPECT_EQ(j.label(), "jitter.n1");
  const PlotImage chart = plot_importance({c, j}, 10, "top");
  EXPECT_GT(chart.width, 300);
  EXPECT_EQ(chart.rgb.size(), size_t(3) * chart.width * chart.height);
}

// Bad input: a clear message, a non-zero status, and no file left behind.
TEST(ImportanceCommandTest, RefusalsLeaveNoOutput) {
  ASSERT_TRUE(fs::exists(kInfer)) << kInfer << " not built";
  const std::string trace_model = fresh_dir("refuse_trace"), rgb_model = fresh_dir("refuse_rgb"), outs = fresh_dir("refuse_out");
  train_denoiser(tiny_config(FeatureSet::Trace, "full"), trace_model, one_thread());
  train_denoiser(tiny_config(FeatureSet::Rgb, "full"), rgb_model, one_thread());
  fs::create_directories(outs);
  const std::string infer = kInfer + " --threads 1 --importance " + outs + "/s.txt";
  const std::pair<std::string, int> refusals[] = {
      {" --model " + rgb_model, 1},                       // no trace features
      {" --model " + outs + "/missing", 1},               // not a model directory
      {" --model " + trace_model + " -o " + outs + "/d.exr", 2},  // a denoising output
      {" --model " + trace_model + " --importance-plot " + outs + "/s.jpg", 2},
      {" --model " + trace_model + " --images 9", 1},     // more images than the test set has
      {" --model " + trace_model + " --importance-plot " + outs + "/no_dir/s.png", 1}};
  for (const auto& [extra, status] : refusals) {
    SCOPED_TRACE(extra);
    EXPECT_EQ(run(infer + extra + " > /dev/null 2>&1"), status);
    EXPECT_FALSE(fs::exists(outs + "/s.txt"));
    EXPECT_FALSE(fs::exists(outs + "/s.png"));
    EXPECT_FALSE(fs::exists(outs + "/d.exr"));
  }
  EXPECT_EQ(run(kInfer + " --threads 1 --model " + trace_model + " --images 1 --importance " + outs + "/no_dir/s.txt > /dev/null 2>&1"), 1);
  EXPECT_EQ(run(kInfer + " --threads 1 --model " + trace_model + " --images 1 > /dev/null 2>&1"), 2);  // --images needs --importance
  EXPECT_EQ(run(infer + " --model " + trace_model + " --test-set closer > " + outs + "/stdout.txt 2>&1"), 0);
  EXPECT_TRUE(fs::exists(outs + "/s.txt"));
  EXPECT_TRUE(fs::exists(outs + "/s.png"));
  EXPECT_NE(read_file(outs + "/stdout.txt").find("top channels"), std::string::npos);
  for (const auto& d : {trace_model, rgb_model, outs}) fs::remove_all(d);
}

}  // namespace
}  // namespace st
