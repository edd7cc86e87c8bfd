#include "runtime/simulation.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <stdexcept>
#include <string>

#include "runtime/executor.h"
#include "runtime/texture.h"

namespace st {

namespace {

bool known_uniform(const std::string& n) {
  return n == "iResolution" || n == "iTime" || n == "iTimeDelta" || n == "iFrameRate" || n == "iFrame" ||
         n == "iMouse" || n == "iChannelResolution[0]" || n == "iChannelResolution[1]";
}

}  // namespace

struct Simulator::Impl {
  Program program;
  int agents;
  Executor executor;
  size_t output_component_count = 0;

  Impl(const Program& p, int a, int threads)
      : program(p), agents(a), executor(program, ExecutorOptions{.threads = threads}) {}

  double uniform_value(const InputSlot& slot, int systems, float dt, float time) const {
    const std::string& n = slot.name;
    const int c = slot.component;
    if (n == "iResolution" || n == "iChannelResolution[0]" || n == "iChannelResolution[1]")
      return c == 0 ? agents : c == 1 ? systems : 1.0;
    if (n == "iTimeDelta") return dt;
    if (n == "iFrameRate") return 1.0 / dt;
    if (n == "iTime") return time;
    return 0.0;  // iFrame, iMouse
  }
};

Simulator::Simulator(const Program& program, int agents, int threads) {
  if (agents <= 0) throw std::invalid_argument("Simulator: the agent count must be positive");
  for (const InputSlot& slot : program.inputs) {
    switch (slot.kind) {
      case InputKind::FragCoord:
        if (slot.component > 1) throw std::runtime_error("fragCoord has only components x and y");
        break;
      case InputKind::Uniform:
        if (!known_uniform(slot.name))
          throw std::runtime_error("a simulation program may read iResolution, iTime, iTimeDelta, iFrame, iMouse "
                                   "and iChannelResolution[0..1], not '" + slot.name + "'");
        break;
      case InputKind::QuadParity:
        throw std::runtime_error("a simulation program cannot take derivatives (dFdx, dFdy, fwidth): its lanes "
                                 "are agents, not neighbouring pixels");
      case InputKind::PerPixel:
        throw std::runtime_error("a simulation program cannot read the renderer input '" + slot.name +
                                 "': its lanes are agents, not pixels of a scene");
    }
    if (slot.kind == InputKind::FragCoord && slot.type != Type::F32)
      throw std::runtime_error("fragCoord must be float-typed");
  }
  for (int channel : program.textures_used)
    if (channel > 1)
      throw std::runtime_error("a simulation program reads its state from iChannel0 and iChannel1 only, not iChannel" +
                               std::to_string(channel));
  if (program.outputs.empty() || program.outputs[0].components.size() != size_t(kAgentStateSize))
    throw std::runtime_error("a simulation program writes the next state to a 4-component fragColor");
  if (program.outputs.size() > 2)
    throw std::runtime_error("a simulation program has at most two outputs (fragColor and the next iChannel1 texel), "
                             "not " + std::to_string(program.outputs.size()));
  if (program.outputs.size() > 1 && program.outputs[1].components.size() != size_t(kAgentStateSize))
    throw std::runtime_error("a simulation program's second output '" + program.outputs[1].name +
                             "' (the next iChannel1 texel) must have 4 components");
  impl_ = std::make_unique<Impl>(program, agents, threads);
  impl_->output_component_count = impl_->executor.output_plane_count();
}

Simulator::~Simulator() = default;

std::vector<size_t> Simulator::row_channels() const {
  const Program& p = impl_->program;
  enum Source : uint8_t { kConstant, kRow, kOther };
  std::vector<Source> source(p.graph.nodes.size(), kOther);
  for (size_t n = 0; n < source.size(); ++n) {
    const Node& node = p.graph.nodes[n];
    if (node.op == Op::Const) {
      source[n] = kConstant;
    } else if (node.op == Op::Input) {
      const InputSlot& slot = p.inputs[node.imm];
      source[n] = slot.kind == InputKind::FragCoord && slot.component == 1 ? kRow : kOther;
    } else if (node.op != Op::Texture) {  // a texel is the state, wherever it is read
      Source s = kConstant;
      for (int i = 0; i < node.num_args; ++i) s = std::max(s, source[node.arg(i)]);
      source[n] = s;
    }
  }
  std::vector<size_t> rows;
  for (size_t c = 0; c < p.trace.size(); ++c)
    if (source[p.trace[c]] == kRow) rows.push_back(c);
  return rows;
}

int Simulator::agents() const { return impl_->agents; }
bool Simulator::has_second_output() const { return impl_->program.outputs.size() > 1; }
size_t Simulator::trace_length() const { return impl_->program.trace.size(); }

void Simulator::step(std::span<const float> states, std::span<const float> dt, std::vector<float>& next,
                     std::vector<float>* trace, const StepExtras& extras) const {
  const Impl& m = *impl_;
  const size_t agents = size_t(m.agents);
  const size_t systems = dt.size();
  if (states.size() != systems * agents * kAgentStateSize)
    throw std::invalid_argument("Simulator::step: " + std::to_string(states.size()) + " state values for " +
                                std::to_string(systems) + " systems of " + std::to_string(agents) + " agents");
  for (float d : dt)
    if (!std::isfinite(d)) throw std::invalid_argument("Simulator::step: a step length is not finite");
  if (!extras.channel1.empty() && extras.channel1.size() != states.size())
    throw std::invalid_argument("Simulator::step: the iChannel1 table holds " + std::to_string(extras.channel1.size()) +
                                " values, the state table " + std::to_string(states.size()));
  if (extras.next_second && !has_second_output())
    throw std::invalid_argument("Simulator::step: the program has no second output");
  const size_t lanes = systems * agents;
  const size_t channels = m.program.trace.size();
  next.resize(lanes * kAgentStateSize);
  if (extras.next_second) extras.next_second->resize(lanes * kAgentStateSize);
  if (trace) trace->resize(channels * lanes);
  if (systems == 0) return;

  ImageTextureSampler textures;
  textures.set(0, Texture(int(agents), int(systems), std::vector<float>(states.begin(), states.end())));
  if (!extras.channel1.empty())
    textures.set(1, Texture(int(agents), int(systems), std::vector<float>(extras.channel1.begin(), extras.channel1.end())));

  // Systems of one step length share an executor call (iTimeDelta is a uniform).
  std::map<float, std::vector<size_t>> groups;
  for (size_t s = 0; s < systems; ++s) groups[dt[s]].push_back(s);
  const bool one_group = groups.size() == 1;

  std::vector<float> frag_x, frag_y, outputs, group_trace;
  std::vector<uint32_t> uniforms(m.program.inputs.size());
  for (const auto& [step_length, members] : groups) {
    const size_t count = members.size() * agents;
    frag_x.resize(count);
    frag_y.resize(count);
    for (size_t g = 0; g < members.size(); ++g)
      for (size_t a = 0; a < agents; ++a) {
        frag_x[g * agents + a] = float(a) + 0.5f;
        frag_y[g * agents + a] = float(members[g]) + 0.5f;
      }
    std::vector<const void*> inputs(m.program.inputs.size());
    for (size_t i = 0; i < inputs.size(); ++i) {
      const InputSlot& slot = m.program.inputs[i];
      if (slot.kind == InputKind::FragCoord) {
        inputs[i] = slot.component == 0 ? frag_x.data() : frag_y.data();
      } else {
        uniforms[i] = input_bits(m.uniform_value(slot, int(systems), step_length, extras.time), slot.type);
        inputs[i] = &uniforms[i];
      }
    }
    outputs.resize(m.output_component_count * count);
    std::vector<float*> output_planes(m.output_component_count);
    for (size_t c = 0; c < output_planes.size(); ++c) output_planes[c] = outputs.data() + c * count;
    // One group writes the trace in place; several write theirs aside and scatter it.
    float* trace_base = nullptr;
    if (trace) {
      if (one_group) {
        trace_base = trace->data();
      } else {
        group_trace.resize(channels * count);
        trace_base = group_trace.data();
      }
    }
    std::vector<float*> trace_planes(trace ? channels : 0);
    for (size_t c = 0; c < trace_planes.size(); ++c) trace_planes[c] = trace_base + c * count;
    m.executor.run(count, inputs, output_planes, trace_planes, &textures);

    for (size_t g = 0; g < members.size(); ++g)
      for (size_t a = 0; a < agents; ++a)
        for (int j = 0; j < kAgentStateSize; ++j)
          next[(members[g] * agents + a) * kAgentStateSize + j] = outputs[size_t(j) * count + g * agents + a];
    if (extras.next_second)
      for (size_t g = 0; g < members.size(); ++g)
        for (size_t a = 0; a < agents; ++a)
          for (int j = 0; j < kAgentStateSize; ++j)
            (*extras.next_second)[(members[g] * agents + a) * kAgentStateSize + j] =
                outputs[size_t(kAgentStateSize + j) * count + g * agents + a];
    if (trace && !one_group)
      for (size_t c = 0; c < channels; ++c)
        for (size_t g = 0; g < members.size(); ++g)
          std::memcpy(trace->data() + c * lanes + members[g] * agents, group_trace.data() + c * count + g * agents,
                      agents * sizeof(float));
  }
}

}  // namespace st
