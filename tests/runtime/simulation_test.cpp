// The simulation runner (runtime/simulation.h) on the boids program: a step is the rules of
// shaders/boids.glsl exactly, transcribed here in C++ float arithmetic in the program's order.
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <bit>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>
#include <vector>

#include "compiler/compile.h"
#include "compiler/passes/pipeline.h"
#include "runtime/simulation.h"

namespace st {
namespace {

constexpr int kBoids = 40;

struct V2 {
  float x, y;
};
V2 operator+(V2 a, V2 b) { return {a.x + b.x, a.y + b.y}; }
V2 operator-(V2 a, V2 b) { return {a.x - b.x, a.y - b.y}; }
V2 operator*(V2 a, float s) { return {a.x * s, a.y * s}; }
V2 operator*(float s, V2 a) { return {s * a.x, s * a.y}; }
V2 operator/(V2 a, float s) { return {a.x / s, a.y / s}; }
float length(V2 v) { return std::sqrt(v.x * v.x + v.y * v.y); }

V2 limit(V2 v, float max_length) {
  const float l = length(v);
  return l > max_length ? v * (max_length / l) : v;
}
V2 steer(V2 desired, V2 v) {
  const float l = length(desired);
  return l > 0.0f ? limit(desired * (25.0f / l) - v, 0.5f) : V2{0, 0};
}

// One step of one flock (states: kBoids x (p.x, p.y, v.x, v.y)), as the paper's rules say
// (docs/REPRODUCTION.md §25) and in the order shaders/boids.glsl computes them.
std::vector<float> boids_step(const std::vector<float>& states, float dt) {
  std::vector<float> next(states.size());
  for (int me = 0; me < kBoids; ++me) {
    const V2 p{states[me * 4 + 0], states[me * 4 + 1]};
    const V2 v{states[me * 4 + 2], states[me * 4 + 3]};
    V2 position_sum{0, 0}, velocity_sum{0, 0}, repulsion{0, 0};
    float friends = 0, close = 0;
    for (int j = 0; j < kBoids; ++j) {
      const V2 op{states[j * 4 + 0], states[j * 4 + 1]};
      const V2 ov{states[j * 4 + 2], states[j * 4 + 3]};
      const V2 d = p - op;
      const float d2 = d.x * d.x + d.y * d.y;
      if (d2 < 225.0f && j != me) {
        position_sum = position_sum + op;
        velocity_sum = velocity_sum + ov;
        friends += 1.0f;
      }
      if (d2 < 400.0f && j != me) {
        const float dn = std::max(std::sqrt(d2), 1e-4f);
        repulsion = repulsion + 3.0f * d * (1.0f / dn) * (1.0f / dn - 1.0f / 20.0f);
        close += 1.0f;
      }
    }
    V2 cohesion{0, 0}, alignment{0, 0};
    if (friends > 0.5f) {
      cohesion = steer(position_sum / friends - p, v);
      alignment = steer(velocity_sum / friends, v);
    }
    const V2 separation = close > 0.5f ? steer(repulsion, v) : V2{0, 0};
    V2 wall{0, 0};
    const float left = p.x + 96.0f, bottom = p.y + 64.0f, right = 96.0f - p.x, top = 64.0f - p.y;
    if (left < 10.0f) wall.x += (left - 10.0f) * (left - 10.0f);
    if (bottom < 10.0f) wall.y += (bottom - 10.0f) * (bottom - 10.0f);
    if (right < 10.0f) wall.x -= (right - 10.0f) * (right - 10.0f);
    if (top < 10.0f) wall.y -= (top - 10.0f) * (top - 10.0f);
    const V2 border = steer(wall, v);
    const V2 acceleration = limit(cohesion + 2.0f * separation + alignment + 10.0f * border, 0.5f);
    const V2 velocity = limit(v + acceleration, 25.0f);
    const V2 position = p + velocity * dt;
    next[me * 4 + 0] = position.x;
    next[me * 4 + 1] = position.y;
    next[me * 4 + 2] = velocity.x;
    next[me * 4 + 3] = velocity.y;
  }
  return next;
}

Program compile_program(const std::string& source, bool trace) {
  CompileResult r = compile_source(source, "test.glsl");
  EXPECT_TRUE(r.ok()) << r.format_diagnostics();
  Program p = *r.program;
  if (trace) {
    TracePipelineOptions options;
    options.strategy = "full";
    run_trace_passes(p, options);
  }
  return p;
}

Program boids_program(bool trace) {
  const std::string path = SHADETRACE_SOURCE_DIR "/shaders/boids.glsl";
  std::ifstream in(path);
  return compile_program(std::string(std::istreambuf_iterator<char>(in), {}), trace);
}

// Flocks packed close enough that every rule fires: neighbours, repulsion, walls.
std::vector<float> random_flocks(int flocks, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> x(-100, 100), y(-68, 68), v(-25, 25);
  std::vector<float> s(size_t(flocks) * kBoids * 4);
  for (size_t i = 0; i < s.size(); i += 4) {
    s[i] = x(rng) * (i % 16 == 0 ? 1.0f : 0.2f);
    s[i + 1] = y(rng) * (i % 16 == 0 ? 1.0f : 0.2f);
    s[i + 2] = v(rng);
    s[i + 3] = v(rng);
  }
  // Two boids on the same spot: the repulsion's 1e-4 floor.
  s[4] = s[0];
  s[5] = s[1];
  return s;
}

TEST(SimulationTest, BoidsStepIsTheDirectTranscriptionBitForBit) {
  const Simulator simulator(boids_program(false), kBoids, 2);
  const int flocks = 7;
  const std::vector<float> states = random_flocks(flocks, 3);
  for (const float dt : {1.0f / 120.0f, 20.0f / 120.0f}) {
    std::vector<float> next;
    simulator.step(states, std::vector<float>(flocks, dt), next);
    for (int f = 0; f < flocks; ++f) {
      const std::vector<float> flock(states.begin() + f * kBoids * 4, states.begin() + (f + 1) * kBoids * 4);
      const std::vector<float> expected = boids_step(flock, dt);
      for (int i = 0; i < kBoids * 4; ++i)
        ASSERT_EQ(std::bit_cast<uint32_t>(next[size_t(f) * kBoids * 4 + i]), std::bit_cast<uint32_t>(expected[i]))
            << "flock " << f << " boid " << i / 4 << " state " << i % 4 << " dt " << dt;
    }
  }
}

TEST(SimulationTest, SystemsOfDifferentStepLengthsGetWhatEachGetsAlone) {
  const Simulator simulator(boids_program(true), kBoids, 2);
  ASSERT_GT(simulator.trace_length(), 1000u);  // every neighbour's interaction is traced
  // fragCoord.y and me.y: where a flock sits in the table.
  EXPECT_EQ(simulator.row_channels(), (std::vector<size_t>{1, 3}));
  const int flocks = 5;
  const std::vector<float> states = random_flocks(flocks, 9);
  const std::vector<float> dt = {0.5f, 0.1f, 0.5f, 0.25f, 0.1f};
  std::vector<float> next, trace;
  simulator.step(states, dt, next, &trace);
  const size_t lanes = size_t(flocks) * kBoids;
  ASSERT_EQ(trace.size(), simulator.trace_length() * lanes);
  for (int f = 0; f < flocks; ++f) {
    const std::vector<float> one(states.begin() + f * kBoids * 4, states.begin() + (f + 1) * kBoids * 4);
    std::vector<float> one_next, one_trace;
    simulator.step(one, std::vector<float>{dt[size_t(f)]}, one_next, &one_trace);
    EXPECT_EQ(0, std::memcmp(one_next.data(), next.data() + size_t(f) * kBoids * 4, one_next.size() * sizeof(float)));
    const std::vector<size_t> rows = simulator.row_channels();
    for (size_t c = 0; c < simulator.trace_length(); ++c) {
      if (std::find(rows.begin(), rows.end(), c) != rows.end()) continue;
      ASSERT_EQ(0, std::memcmp(one_trace.data() + c * kBoids, trace.data() + c * lanes + size_t(f) * kBoids,
                               kBoids * sizeof(float)))
          << "channel " << c << " flock " << f;
    }
  }
}

TEST(SimulationTest, ProgramsThatAreNoSimulationsAreRefusedWithTheReason) {
  const auto refused = [](const std::string& source, const std::string& reason) {
    try {
      Simulator s(compile_program(source, false), 4);
      ADD_FAILURE() << "accepted: " << source;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(reason), std::string::npos) << e.what();
    }
  };
  refused("in vec3 rayDir;\nvoid mainImage(out vec4 c, in vec2 f) { c = vec4(rayDir, 1.0); }", "rayDir");
  refused("void mainImage(out vec4 c, in vec2 f) { c = texelFetch(iChannel2, ivec2(f), 0); }", "iChannel2");
  refused("out vec2 second;\nvoid mainImage(out vec4 c, in vec2 f) { c = vec4(0.0); second = f; }", "second");
  refused("out vec4 a;\nout vec4 b;\nvoid mainImage(out vec4 c, in vec2 f) { c = vec4(0.0); a = c; b = c; }",
          "at most two outputs");
  refused("void mainImage(out vec4 c, in vec2 f) { c = vec4(dFdx(f.x)); }", "derivatives");
  EXPECT_THROW(Simulator(boids_program(false), 0), std::invalid_argument);
  const Simulator simulator(boids_program(false), kBoids);
  std::vector<float> next;
  EXPECT_THROW(simulator.step(std::vector<float>(10), std::vector<float>{0.1f}, next), std::invalid_argument);
  EXPECT_THROW(simulator.step(std::vector<float>(kBoids * 4), std::vector<float>{NAN}, next), std::invalid_argument);
  // A second output or a second table the program or the call does not have.
  std::vector<float> second;
  EXPECT_THROW(simulator.step(std::vector<float>(kBoids * 4), std::vector<float>{0.1f}, next, nullptr,
                              StepExtras{{}, &second}),
               std::invalid_argument);
  const std::vector<float> short_table(8);
  EXPECT_THROW(simulator.step(std::vector<float>(kBoids * 4), std::vector<float>{0.1f}, next, nullptr,
                              StepExtras{short_table}),
               std::invalid_argument);
}

// A grid simulation (shaders/fluid.glsl's shape): iChannel1 is a second table, the second
// output its next values, iTime the step's start; a cell reads its neighbours with wrapping.
TEST(SimulationTest, ASecondTableSecondOutputAndTimeReachTheProgram) {
  const std::string source =
      "out vec4 second;\n"
      "void mainImage(out vec4 c, in vec2 f) {\n"
      "  ivec2 size = ivec2(iResolution.xy);\n"
      "  ivec2 right = (ivec2(f) + ivec2(1, 0)) % size;\n"
      "  c = texelFetch(iChannel0, right, 0) + vec4(iTime);\n"
      "  second = 2.0 * texelFetch(iChannel1, ivec2(f), 0) + textureLod(iChannel0, f / iResolution.xy, 0.0);\n"
      "}\n";
  const int width = 3, height = 2;
  const Simulator simulator(compile_program(source, true), width);
  ASSERT_TRUE(simulator.has_second_output());
  std::vector<float> a(width * height * 4), b(a.size());
  for (size_t i = 0; i < a.size(); ++i) a[i] = float(i), b[i] = float(100 + i);
  std::vector<float> next, second, trace;
  simulator.step(a, std::vector<float>(height, 0.1f), next, &trace, StepExtras{b, &second, 5.0f});
  ASSERT_EQ(next.size(), a.size());
  ASSERT_EQ(second.size(), a.size());
  EXPECT_EQ(trace.size(), simulator.trace_length() * width * height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      for (int j = 0; j < 4; ++j) {
        const size_t at = (size_t(y) * width + x) * 4 + j, right = (size_t(y) * width + (x + 1) % width) * 4 + j;
        EXPECT_EQ(next[at], a[right] + 5.0f);
        EXPECT_EQ(second[at], 2.0f * b[at] + a[at]);  // the texel centre samples the texel exactly
      }
}

}  // namespace
}  // namespace st
