// Subsampling strategies: each reaches its target on a trace of known shape.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>

#include "compiler/passes/cluster_channels.h"
#include "compiler/passes/pipeline.h"
#include "compiler/passes/subsample.h"
#include "tests/compiler/passes_fixture.h"

namespace st {
namespace {

using testing::TestProgram;

constexpr int kIterations = 12, kBodyNodes = 40, kOutsideNodes = 120;

// 120 channels outside any loop, then a plain loop of 12 iterations x 40 channels
// (accumulating a carried variable s): 600 channels in all.
void build(TestProgram& t) {
  const NodeId x = t.frag_x(), y = t.frag_y();
  NodeId v = x;
  t.at(1, "pre");
  for (int step = 0; step < (kOutsideNodes - 2) / 2; ++step) v = t.op(Op::Sin, {t.add(v, y)});  // 2 channels
  const int loop = t.begin_loop(kIterations);
  CarriedValue s{"s", x, {}, true};
  NodeId prev = x;
  for (int it = 0; it < kIterations; ++it) {
    t.in_loop(loop, it);
    t.at(10, "body");
    NodeId w = prev;
    for (int k = 0; k < kBodyNodes - 1; ++k) w = t.op(k % 2 ? Op::Sin : Op::Cos, {w});
    t.at(11, "s");
    prev = t.mul(w, v);
    s.after.push_back(prev);
  }
  t.out_of_loop();
  t.program.loops[static_cast<size_t>(loop)].carried = {s};
  t.program.loops[static_cast<size_t>(loop)].trace_class = LoopClassOverride::Plain;
  t.output("fragColor", {prev, prev, prev, t.c(1)});
  t.trace_reachable();
}

TEST(PassesSubsampleTest, TestGraphHasTheIntendedShape) {
  TestProgram t;
  build(t);
  EXPECT_EQ(t.program.trace.size(), static_cast<size_t>(kOutsideNodes + kIterations * kBodyNodes));
}

TEST(PassesSubsampleTest, UniformPositionsAreWithinFivePercentAndEvenlySpread) {
  for (size_t length : {201, 250, 300, 399, 401, 600, 1000, 1541, 4999, 100000}) {
    for (size_t target : {50, 101, 200}) {
      const std::vector<size_t> p = uniform_positions(length, target);
      EXPECT_LE(std::abs(static_cast<double>(p.size()) - target), 0.05 * target) << length << " " << target;
      ASSERT_FALSE(p.empty());
      EXPECT_EQ(p.front(), 0u);
      for (size_t i = 1; i < p.size(); ++i) {
        EXPECT_GT(p[i], p[i - 1]);
        // no gap longer than twice the mean stride
        EXPECT_LE(p[i] - p[i - 1], 2 * length / p.size() + 1);
      }
    }
  }
  EXPECT_EQ(uniform_positions(150, 200).size(), 150u);  // shorter than the target: all
  // An exact integer stride is used when one fits: 400 -> every 2nd.
  const std::vector<size_t> every2 = uniform_positions(400, 200);
  ASSERT_EQ(every2.size(), 200u);
  EXPECT_EQ(every2[1], 2u);
}

void expect_hits_target(const std::string& strategy, size_t target, bool exact) {
  TestProgram t;
  build(t);
  const PassOutcome r = subsample_trace(t.program, parse_subsample_strategy(strategy), static_cast<int>(target));
  const double n = static_cast<double>(t.program.trace.size());
  if (exact) EXPECT_EQ(t.program.trace.size(), target) << strategy;
  else EXPECT_LE(std::abs(n - static_cast<double>(target)), 0.05 * static_cast<double>(target)) << strategy << " " << n;
  EXPECT_EQ(r.removed, static_cast<size_t>(kOutsideNodes + kIterations * kBodyNodes) - t.program.trace.size());
}

TEST(PassesSubsampleTest, EveryStrategyHitsItsTarget) {
  expect_hits_target("uniform", 200, false);
  expect_hits_target("uniform", 37, false);
  expect_hits_target("loop:3", 200, false);
  expect_hits_target("loop", 200, false);
  expect_hits_target("first", 100, false);
  expect_hits_target("last", 100, false);
  expect_hits_target("first_last", 150, false);
  expect_hits_target("mean_var", 80, false);
  expect_hits_target("cluster", 200, true);
  expect_hits_target("cluster", 25, true);
}

TEST(PassesSubsampleTest, StratifiedKeepsOneRandomChannelPerBlock) {
  const std::vector<size_t> p = stratified_positions(103, 4, 7);
  ASSERT_EQ(p.size(), 26u);  // 25 full blocks and a short one
  std::set<size_t> offsets;
  for (size_t b = 0; b < p.size(); ++b) {
    EXPECT_GE(p[b], 4 * b);
    EXPECT_LT(p[b], std::min<size_t>(4 * b + 4, 103));
    offsets.insert(p[b] - 4 * b);
  }
  EXPECT_GT(offsets.size(), 1u);                         // random within the block, not a stride
  EXPECT_EQ(stratified_positions(103, 4, 7), p);         // deterministic in the seed
  EXPECT_NE(stratified_positions(103, 4, 8), p);
  // "stratified" alone picks uniform's stride: 599 other channels at target 199 -> blocks of 3.
  TestProgram t;
  build(t);
  subsample_trace(t.program, parse_subsample_strategy("stratified"), 200);
  EXPECT_EQ(t.program.trace.size(), 201u);  // ceil(599 / 3) + the output
  EXPECT_THROW(parse_subsample_strategy("stratified:0"), std::invalid_argument);
}

TEST(PassesSubsampleTest, StrategyAndTargetSplitAtTheRightColon) {
  int target = 0;
  EXPECT_EQ(split_strategy_and_target("uniform", &target), "uniform");
  EXPECT_EQ(target, 0);  // untouched
  EXPECT_EQ(split_strategy_and_target("uniform:300", &target), "uniform");
  EXPECT_EQ(target, 300);
  target = 0;
  EXPECT_EQ(split_strategy_and_target("stratified:2", &target), "stratified:2");  // a block size
  EXPECT_EQ(target, 0);
  EXPECT_EQ(split_strategy_and_target("stratified:2:150", &target), "stratified:2");
  EXPECT_EQ(target, 150);
  EXPECT_EQ(split_strategy_and_target("loop:4", &target), "loop:4");
  EXPECT_EQ(split_strategy_and_target("ranked_low:x.txt:20", &target), "ranked_low:x.txt");
  EXPECT_EQ(target, 20);
  EXPECT_THROW(split_strategy_and_target("uniform:many", &target), std::invalid_argument);
  EXPECT_THROW(split_strategy_and_target("nonsense", &target), std::invalid_argument);
}

TEST(PassesSubsampleTest, EveryStrategyKeepsTheOutputs) {
  for (const char* strategy : {"uniform", "stratified:5", "loop:5", "first", "last", "mean_var", "cluster"}) {
    TestProgram t;
    build(t);
    subsample_trace(t.program, parse_subsample_strategy(strategy), 30);
    const NodeId output = t.program.outputs[0].components[0];
    EXPECT_EQ(std::count(t.program.trace.begin(), t.program.trace.end(), output), 1) << strategy;
  }
}

TEST(PassesSubsampleTest, FullKeepsEverything) {
  TestProgram t;
  build(t);
  const std::vector<NodeId> before = t.program.trace;
  subsample_trace(t.program, parse_subsample_strategy("full"), 200);
  EXPECT_EQ(t.program.trace, before);
}

TEST(PassesSubsampleTest, LoopStrategiesKeepTheRightIterations) {
  auto iterations_kept = [](const std::string& strategy) {
    TestProgram t;
    build(t);
    subsample_trace(t.program, parse_subsample_strategy(strategy), 100000);  // no uniform step
    std::vector<int> its;
    const NodeId output = t.program.outputs[0].components[0];  // always kept (last iteration)
    for (NodeId id : t.program.trace) {
      if (id == output) continue;
      const LoopContext c = t.program.graph[id].loop;
      if (c.loop >= 0 && (its.empty() || its.back() != c.iteration)) its.push_back(c.iteration);
    }
    return its;
  };
  EXPECT_EQ(iterations_kept("loop:5"), (std::vector<int>{0, 5, 10}));
  EXPECT_EQ(iterations_kept("first"), (std::vector<int>{0}));
  EXPECT_EQ(iterations_kept("last"), (std::vector<int>{kIterations - 1}));
  EXPECT_EQ(iterations_kept("first_last"), (std::vector<int>{0, kIterations - 1}));
}

TEST(PassesSubsampleTest, IterativeLoopsAreLeftAlone) {
  TestProgram t;
  build(t);
  t.program.loops[0].trace_class = LoopClassOverride::Iterative;
  const size_t before = t.program.trace.size();
  subsample_trace(t.program, parse_subsample_strategy("first"), 100000);
  EXPECT_EQ(t.program.trace.size(), before);
}

TEST(PassesSubsampleTest, MeanVarAddsCorrectSummaryNodes) {
  TestProgram t;
  build(t);
  const CarriedValue s = t.program.loops[0].carried[0];
  subsample_trace(t.program, parse_subsample_strategy("mean_var"), 100000);
  // The channels outside the loop, the two summaries, and the output (always kept).
  ASSERT_EQ(t.program.trace.size(), static_cast<size_t>(kOutsideNodes + 3));
  EXPECT_EQ(t.program.trace.back(), t.program.outputs[0].components[0]);
  const NodeId mean = t.program.trace[kOutsideNodes], var = t.program.trace[kOutsideNodes + 1];
  EXPECT_EQ(t.program.graph.name_of(mean), "mean(s)");
  EXPECT_EQ(t.program.graph.name_of(var), "var(s)");
  // Compare with the statistics of the carried values, evaluated at one pixel.
  std::vector<Value> in{Value::f(3.5f), Value::f(-1.25f)};
  const std::vector<Value> all = interpret(t.program.graph, in);
  double m = 0, m2 = 0;
  for (NodeId a : s.after) m += all[a].as_f(), m2 += double(all[a].as_f()) * all[a].as_f();
  m /= kIterations;
  m2 /= kIterations;
  EXPECT_NEAR(all[mean].as_f(), m, 1e-5);
  EXPECT_NEAR(all[var].as_f(), m2 - m * m, 1e-4);
  EXPECT_GE(all[var].as_f(), 0.0f);
}

TEST(PassesSubsampleTest, ClusterKeepsOneOfPerfectlyCorrelatedChannels) {
  TestProgram t;
  const NodeId x = t.frag_x(), y = t.frag_y();
  const NodeId a = t.op(Op::Sin, {t.mul(x, t.c(0.01f))});
  const NodeId b = t.op(Op::Cos, {t.mul(y, t.c(0.013f))});
  const NodeId a2 = t.mul(a, t.c(3));  // exactly correlated with a
  t.output("fragColor", {a, a2, b, t.c(1)});
  t.program.trace = {a, a2, b};
  EXPECT_EQ(cluster_representatives(t.program, 2), (std::vector<size_t>{0, 2}));
}

// The caller's samples decide: channels 0 and 1 move together over them, 2 does not.
TEST(PassesSubsampleTest, ClusterUsesTheSamplesTheCallerGives) {
  const std::vector<float> values = {1, 2, 3, 4,   // channel 0
                                     2, 4, 6, 8,   // channel 1: 2 x channel 0
                                     4, 1, 3, 2};  // channel 2
  EXPECT_EQ(cluster_representatives(values, 3, 2), (std::vector<size_t>{0, 2}));
  EXPECT_THROW(cluster_representatives(std::vector<float>(11, 1.0f), 3, 2), std::runtime_error);
}

// Through the pipeline: TracePipelineOptions::sample_trace replaces the random inputs, and
// sees the program whose trace it is asked about.
TEST(PassesSubsampleTest, ThePipelineClustersOnTheCallersSampler) {
  TestProgram t;
  const NodeId x = t.frag_x(), y = t.frag_y();
  const NodeId a = t.op(Op::Sin, {t.mul(x, t.c(0.01f))});
  const NodeId b = t.op(Op::Cos, {t.mul(y, t.c(0.013f))});
  const NodeId c = t.op(Op::Sin, {t.mul(y, t.c(0.017f))});
  t.output("fragColor", {t.c(0), t.c(0), t.c(0), t.c(1)});
  t.program.trace = {a, b, c};
  TracePipelineOptions o;
  o.strategy = "cluster";
  o.target = 2;
  o.disabled_passes = {"constants", "duplicates", "affine"};
  size_t calls = 0;
  o.sample_trace = [&](const Program& p) {
    ++calls;
    // b and c move together over these samples; a does not.
    std::vector<float> v;
    for (size_t ch = 0; ch < p.trace.size(); ++ch)
      for (int s = 0; s < 8; ++s) v.push_back(p.trace[ch] == a ? float((s * 5) % 8) : float(s) * (p.trace[ch] == b ? 1 : 2));
    return v;
  };
  run_trace_passes(t.program, o);
  EXPECT_EQ(calls, 1u);
  ASSERT_EQ(t.program.trace.size(), 2u);
  EXPECT_EQ(t.program.trace[0], a);
}

TEST(PassesSubsampleTest, RankedPicksHighestOrLowestScores) {
  TestProgram t;
  build(t);
  const std::string path = std::string(SHADETRACE_BINARY_DIR) + "/passes_importance_test.txt";
  {
    std::ofstream f(path);
    f << "# index score\n";
    for (size_t i = 0; i < t.program.trace.size(); ++i) f << i << ' ' << (i % 7 == 0 ? 10.0 + i : 1.0 / (1 + i)) << '\n';
  }
  const std::vector<NodeId> all = t.program.trace;
  subsample_trace(t.program, parse_subsample_strategy("ranked:" + path), 21);
  // The output (channel 599, always kept, counted in the target) and the 20 largest scores:
  // the last 20 multiples of 7 below 599.
  ASSERT_EQ(t.program.trace.size(), 21u);
  for (size_t k = 0; k < 20; ++k) EXPECT_EQ(t.program.trace[k], all[7 * (85 - 19 + k)]) << k;
  EXPECT_EQ(t.program.trace[20], all[599]);

  t.program.trace = all;
  subsample_trace(t.program, parse_subsample_strategy("ranked_low:" + path), 3);
  EXPECT_EQ(t.program.trace, (std::vector<NodeId>{all[597], all[598], all[599]}));
  std::remove(path.c_str());
}

TEST(PassesSubsampleTest, BadStrategiesAndImportanceFilesAreRejected) {
  EXPECT_THROW(parse_subsample_strategy("bogus"), std::invalid_argument);
  EXPECT_THROW(parse_subsample_strategy("loop:0"), std::invalid_argument);
  EXPECT_THROW(parse_subsample_strategy("loop:x"), std::invalid_argument);
  EXPECT_THROW(parse_subsample_strategy("ranked:"), std::invalid_argument);
  const std::string path = std::string(SHADETRACE_BINARY_DIR) + "/passes_importance_bad.txt";
  auto message = [&](const std::string& text) {
    std::ofstream(path) << text;
    try {
      read_importance_file(path, 5);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("0 1\n9 2\n"), path + ":2: channel index 9 out of range (the trace has 5 channels)");
  EXPECT_EQ(message("0 1\nzz\n"), path + ":2: bad number");
  EXPECT_EQ(message("1 1\n1 2\n"), path + ":2: channel 1 listed twice");
  EXPECT_EQ(message("1 2 3\n"), path + ":1: expected 'index score' or 'score'");
  std::remove(path.c_str());
  EXPECT_THROW(read_importance_file(path, 5), std::runtime_error);
}

}  // namespace
}  // namespace st
