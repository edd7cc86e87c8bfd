// The pipeline as a whole: order, switches, dumps, timings, errors; branch emulation;
// depth-first trace order.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "compiler/passes/emulate_branches.h"
#include "compiler/passes/pipeline.h"
#include "compiler/passes/subsample.h"
#include "compiler/passes/trace_order.h"
#include "compiler/trace_manifest.h"
#include "tests/compiler/passes_fixture.h"

namespace st {
namespace {

using testing::TestProgram;

// if (x < 100) v = sin(x) * y; else v = cos(y); fragColor = v
struct Branchy {
  NodeId taken = kNoNode, then_value = kNoNode, else_value = kNoNode;
};
Branchy build_branch(TestProgram& t) {
  const NodeId x = t.frag_x(), y = t.frag_y();
  Branchy b;
  b.taken = t.lt(x, t.c(100));
  const NodeId not_taken = t.op(Op::Not, {b.taken}, Type::Bool);
  t.b.guard = b.taken;
  t.at(5, "v");
  b.then_value = t.mul(t.op(Op::Sin, {x}), y);
  t.b.guard = not_taken;
  b.else_value = t.op(Op::Cos, {y});
  t.b.guard = kNoNode;
  t.at(7, "v");
  const NodeId v = t.select(b.taken, b.then_value, b.else_value);
  t.output("fragColor", {v, v, v, t.c(1)});
  t.trace_reachable();
  return b;
}

TEST(PassesEmulationTest, ZerosExactlyWhereTheBranchWasNotTaken) {
  TestProgram t;
  const Branchy b = build_branch(t);
  const std::vector<NodeId> before = t.program.trace;
  std::vector<std::vector<float>> original;
  const std::vector<float> xs = {10.0f, 99.0f, 100.0f, 500.0f};
  for (float x : xs) original.push_back(t.trace_values({x, 2.5f}));
  emulate_branches(t.program);
  ASSERT_EQ(t.program.trace.size(), before.size());
  size_t wrapped = 0;
  for (size_t k = 0; k < xs.size(); ++k) {
    const bool taken = xs[k] < 100;
    const std::vector<float> v = t.trace_values({xs[k], 2.5f});
    for (size_t i = 0; i < before.size(); ++i) {
      const NodeId guard = t.program.graph[before[i]].guard;
      if (guard == kNoNode) {
        EXPECT_EQ(t.program.trace[i], before[i]);  // unguarded channels are untouched
        continue;
      }
      wrapped += k == 0;
      const bool executed = guard == b.taken ? taken : !taken;
      EXPECT_EQ(v[i], executed ? original[k][i] : 0.0f) << xs[k] << " channel " << i;
    }
  }
  EXPECT_EQ(wrapped, 3u);  // sin(x), sin(x)*y, cos(y)
  // The wrapped channel keeps its provenance.
  const std::vector<TraceChannel> m = trace_manifest(t.program);
  for (const TraceChannel& c : m)
    if (t.program.graph[c.node].op == Op::Select && c.node != before.back()) {
      EXPECT_EQ(c.variable, "v");
    }
}

TEST(PassesEmulationTest, LoopIterationsAfterExitAreZero) {
  // for (i < 3) { if (s > 2) break; s = s + x; } with guards = active masks
  TestProgram t;
  const NodeId x = t.frag_x();
  const int loop = t.begin_loop(3);
  NodeId s = x, active = t.b.constant_bool(true);
  std::vector<NodeId> updates;
  for (int i = 0; i < 3; ++i) {
    t.in_loop(loop, i);
    t.b.guard = kNoNode;
    active = t.op(Op::And, {active, t.op(Op::Le, {s, t.c(2)}, Type::Bool)}, Type::Bool);
    t.b.guard = active;
    const NodeId u = t.op(Op::Exp, {t.add(s, x)});
    updates.push_back(u);
    t.b.guard = kNoNode;
    s = t.select(active, u, s);
  }
  t.out_of_loop();
  t.output("fragColor", {s, s, s, t.c(1)});
  t.program.trace = updates;
  emulate_branches(t.program);
  // x = 0.5: exp(1) = 2.718 > 2 after iteration 0, so iterations 1 and 2 are zero.
  const std::vector<float> v = t.trace_values({0.5f});
  EXPECT_FLOAT_EQ(v[0], std::exp(1.0f));
  EXPECT_EQ(v[1], 0.0f);
  EXPECT_EQ(v[2], 0.0f);
  // x = -5: stays below 2, every iteration runs.
  const std::vector<float> w = t.trace_values({-5.0f});
  for (float value : w) EXPECT_NE(value, 0.0f);
}

TEST(PassesPipelineTest, RunsEveryPassInOrderAndReportsLengths) {
  TestProgram t;
  build_branch(t);
  const size_t start = t.program.trace.size();
  TracePipelineOptions o;
  o.target = 3;
  const std::vector<PassReport> r = run_trace_passes(t.program, o);
  ASSERT_EQ(r.size(), trace_pass_names().size());
  size_t length = start;
  for (size_t i = 0; i < r.size(); ++i) {
    EXPECT_EQ(r[i].pass, trace_pass_names()[i]);
    if (r[i].pass == "emulate") continue;
    EXPECT_EQ(r[i].trace_length_after + r[i].removed, length) << r[i].pass;
    length = r[i].trace_length_after;
  }
  EXPECT_EQ(t.program.trace.size(), 3u);
  EXPECT_EQ(r.back().note, "off (emulate_branches not set)");
}

TEST(PassesPipelineTest, DisabledPassesDumpsAndTimings) {
  TestProgram t;
  build_branch(t);
  const size_t start = t.program.trace.size();
  TracePipelineOptions o;
  o.disabled_passes = {"constants", "subsample", "affine"};
  o.dump_after = "blackbox";
  o.time_passes = true;
  std::ostringstream log;
  const std::vector<PassReport> r = run_trace_passes(t.program, o, &log);
  ASSERT_EQ(r[1].pass, "constants");
  EXPECT_EQ(r[1].note, "disabled");
  EXPECT_EQ(t.program.trace.size(), start);
  const std::string text = log.str();
  EXPECT_NE(text.find("# trace after pass 'blackbox' (" + std::to_string(start) + " channels)"), std::string::npos) << text;
  EXPECT_NE(text.find("= Sin f32"), std::string::npos) << text;
  EXPECT_NE(text.find("test.glsl:5:1"), std::string::npos) << text;
  EXPECT_NE(text.find("# trace pass timings"), std::string::npos);
  EXPECT_NE(text.find("total"), std::string::npos);
}

TEST(PassesPipelineTest, UnknownNamesAreRejectedBeforeAnyWork) {
  TestProgram t;
  build_branch(t);
  const std::vector<NodeId> before = t.program.trace;
  TracePipelineOptions o;
  o.disabled_passes = {"nope"};
  EXPECT_THROW(run_trace_passes(t.program, o), std::invalid_argument);
  o = {};
  o.dump_after = "nope";
  EXPECT_THROW(run_trace_passes(t.program, o), std::invalid_argument);
  o = {};
  o.strategy = "sometimes";
  EXPECT_THROW(run_trace_passes(t.program, o), std::invalid_argument);
  o = {};
  o.trace_order = "random";
  EXPECT_THROW(run_trace_passes(t.program, o), std::invalid_argument);
  EXPECT_EQ(t.program.trace, before);
}

TEST(PassesPipelineTest, EmulationOptionWrapsGuardedChannels) {
  TestProgram t;
  const Branchy b = build_branch(t);
  TracePipelineOptions o;
  o.strategy = "full";
  o.emulate_branches = true;
  run_trace_passes(t.program, o);
  const std::vector<float> v = t.trace_values({500.0f, 1.0f});  // branch not taken
  bool found = false;
  for (size_t i = 0; i < t.program.trace.size(); ++i) {
    const Node& n = t.program.graph[t.program.trace[i]];
    if (n.op == Op::Select && n.arg(1) == b.then_value && t.program.graph[n.arg(2)].op == Op::Const) {
      found = true;
      EXPECT_EQ(v[i], 0.0f);
    }
  }
  EXPECT_TRUE(found);
}

// Importance files index the trace the subsample pass receives: each final channel maps back
// to where it stood there, through subsampling and through emulation's wrapping selects.
TEST(PassesPipelineTest, FinalChannelsMapToTheirPositionsInTheSubsampleInput) {
  TestProgram t;
  build_branch(t);
  TracePipelineOptions o;
  o.strategy = "full";
  const std::vector<PassReport> full = run_trace_passes(t.program, o);
  const std::vector<NodeId> input = subsample_input(full);
  ASSERT_GE(input.size(), 3u);
  for (bool emulate : {false, true}) {
    SCOPED_TRACE(emulate ? "emulated" : "plain");
    TestProgram u;
    build_branch(u);
    TracePipelineOptions so;
    so.strategy = "uniform";
    so.target = 2;
    so.keep_outputs = false;
    so.emulate_branches = emulate;
    const std::vector<PassReport> r = run_trace_passes(u.program, so);
    EXPECT_EQ(subsample_input(r), input);  // the same program, the same passes before subsample
    const std::vector<long> positions = subsample_input_positions(r);
    const std::vector<size_t> expected = uniform_positions(input.size(), 2);
    ASSERT_EQ(positions.size(), expected.size());
    for (size_t i = 0; i < positions.size(); ++i) EXPECT_EQ(positions[i], long(expected[i]));
  }
}

TEST(PassesOrderTest, DepthFirstFollowsThePapersNumbering) {
  // out = (a + b) * a with a = sin(x), b = cos(y): numbering out, then its children
  // (+, a) before expanding +, whose fresh children are b only (a already numbered);
  // then b's child y, then a's child x.
  TestProgram t;
  const NodeId x = t.frag_x(), y = t.frag_y();
  const NodeId a = t.op(Op::Sin, {x}), b = t.op(Op::Cos, {y});
  const NodeId s = t.add(a, b), out = t.mul(s, a);
  t.output("fragColor", {out});
  EXPECT_EQ(depth_first_order(t.program), (std::vector<NodeId>{out, s, a, b, y, x}));
  t.trace_reachable();
  order_trace(t.program, "depth_first");
  EXPECT_EQ(t.program.trace, (std::vector<NodeId>{out, s, a, b, y, x}));
  order_trace(t.program, "program");
  EXPECT_EQ(t.program.trace, (std::vector<NodeId>{x, y, a, b, s, out}));
}

}  // namespace
}  // namespace st
