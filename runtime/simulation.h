// Simulation programs (compiler/LANGUAGE.md, "Simulation programs"): one time step of many
// agents in many independent systems at once, through the same executor and trace as a
// shader's pixels. Lane (agent a, system s) runs the program with fragCoord = (a + 0.5,
// s + 0.5); iChannel0 is the state table, texel (a, s) = that agent's state (4 floats);
// iTimeDelta is the step length of the system; fragColor is the agent's next state.
// iResolution = (agents, systems, 1); iTime is StepExtras::time, iFrame and iMouse are 0.
//
// A grid simulation (shaders/fluid.glsl) is the same with the table's rows as the grid's rows:
// agents = width, systems = height, one step length. Its cells may carry 8 floats: the second
// four in a table bound to iChannel1, updated by the program's second output.
#pragma once

#include <cstddef>
#include <memory>
#include <span>
#include <vector>

#include "compiler/ir.h"

namespace st {

inline constexpr int kAgentStateSize = 4;

// What a step may bind beyond the state table and its step lengths.
struct StepExtras {
  std::span<const float> channel1;          // iChannel1, laid out as the states; empty: unbound
  std::vector<float>* next_second = nullptr;  // receives the program's second output, laid out so
  float time = 0;                           // iTime
};

class Simulator {
 public:
  // Throws std::runtime_error naming what makes `program` no simulation program: a
  // renderer input (rayDir, a hit, ...), a texture other than iChannel0, a derivative, an
  // unknown uniform, no 4-component fragColor, a second output of another size, or a third output.
  Simulator(const Program& program, int agents, int threads = 0);
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  int agents() const;
  size_t trace_length() const;  // Program::trace.size()

  // The trace channels computed from the system's row (fragCoord.y) and constants alone
  // (the row itself, its integer, ...), ascending: they say where a system sits in the state
  // table, nothing about the system, so a learner leaves them out and a system's features
  // are the same wherever it is put.
  std::vector<size_t> row_channels() const;

  // states: systems * agents * 4 floats (system-major, then agent, then state); dt: one
  // step length per system. Writes the next states (same layout) into `next`, and when
  // `trace` is not null Program::trace.size() planes of systems * agents values each
  // (channel-major, lane s * agents + a). Systems with equal dt run in one executor call.
  // Throws std::invalid_argument when the sizes do not fit together, a step length is
  // not finite, or when `extras` asks for a second output the program does not have.
  void step(std::span<const float> states, std::span<const float> dt, std::vector<float>& next,
            std::vector<float>* trace = nullptr, const StepExtras& extras = {}) const;

  bool has_second_output() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace st
