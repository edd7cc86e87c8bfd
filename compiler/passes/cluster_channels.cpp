#include "compiler/passes/cluster_channels.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "compiler/interpreter.h"
#include "compiler/shader_inputs.h"

namespace st {
namespace {

constexpr float kWidth = 960, kHeight = 640;  // the default image size (paper Appendix C)

struct Vec3 { float x, y, z; };

Vec3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<float> n(0.0f, 1.0f);
  for (;;) {
    Vec3 v{n(rng), n(rng), n(rng)};
    const float len = std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
    if (len > 1e-6f) return {v.x / len, v.y / len, v.z / len};
  }
}

float component(const Vec3& v, int c) { return c == 0 ? v.x : c == 1 ? v.y : v.z; }

// Plausible per-pixel values for one sample, by input name (the table of docs/ARCHITECTURE.md §3).
// Uniforms keep the values in `uniforms` so that all samples share a frame.
std::vector<Value> random_inputs(const Program& p, std::mt19937_64& rng, const std::vector<float>& uniforms) {
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  const Vec3 dir = random_unit(rng), normal = random_unit(rng), light = random_unit(rng);
  const Vec3 origin{4 * u01(rng) - 2, 4 * u01(rng) - 2, 4 * u01(rng) - 2};
  const Vec3 hit{4 * u01(rng) - 2, 4 * u01(rng) - 2, 4 * u01(rng) - 2};
  const float frag[2] = {kWidth * u01(rng), kHeight * u01(rng)};
  const bool hit_mask = u01(rng) < 0.5f;
  const float uv[2] = {u01(rng), u01(rng)};
  const float distance = 10 * u01(rng);
  std::vector<Value> values(p.inputs.size());
  for (size_t i = 0; i < p.inputs.size(); ++i) {
    const InputSlot& s = p.inputs[i];
    const int c = std::clamp(s.component, 0, 3);
    float v;
    if (s.kind == InputKind::Uniform) v = uniforms[i];
    else if (s.kind == InputKind::FragCoord) v = frag[std::min(c, 1)];
    else if (s.kind == InputKind::QuadParity) v = std::floor(frag[std::min(c, 1)]) - 2 * std::floor(frag[std::min(c, 1)] / 2);
    else if (const PerPixelInput* in = find_per_pixel_input(s.name); in && in->from_hit && !hit_mask) v = 0.0f;
    else if (s.name == "rayDir") v = component(dir, c);
    else if (s.name == "rayOrigin") v = component(origin, c);
    else if (s.name == "hitMask") v = 1.0f;
    else if (s.name == "hitPosition") v = component(hit, c);
    else if (s.name == "hitNormal") v = component(normal, c);
    else if (s.name == "hitUV") v = uv[std::min(c, 1)];
    else if (s.name == "hitDistance") v = distance;
    else if (s.name == "lightDir") v = component(light, c);
    else v = 2 * u01(rng) - 1;  // an input added to compiler/shader_inputs.h and not yet here
    switch (s.type) {
      case Type::F32: values[i] = Value::f(v); break;
      case Type::I32: values[i] = Value::i(static_cast<int32_t>(v)); break;
      case Type::U32: values[i] = Value::u(static_cast<uint32_t>(std::max(0.0f, v))); break;
      case Type::Bool: values[i] = Value::b(v != 0.0f); break;
    }
  }
  return values;
}

std::vector<float> uniform_values(const Program& p, std::mt19937_64& rng) {
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  std::vector<float> v(p.inputs.size(), 0.0f);
  for (size_t i = 0; i < p.inputs.size(); ++i) {
    const InputSlot& s = p.inputs[i];
    if (s.name == "iResolution") v[i] = s.component == 0 ? kWidth : s.component == 1 ? kHeight : 1.0f;
    else if (s.name == "iTime") v[i] = 10 * u01(rng);
    else if (s.name == "iTimeDelta") v[i] = 1.0f / 60;
    else if (s.name.rfind("iChannelResolution", 0) == 0) v[i] = s.component < 2 ? 256.0f : 1.0f;
    else if (s.name == "iMouse" || s.name == "iFrame") v[i] = 0;
    else v[i] = 2 * u01(rng) - 1;
  }
  return v;
}

float as_float(Value v, Type t) {
  switch (t) {
    case Type::F32: return v.as_f();
    case Type::I32: return static_cast<float>(v.as_i());
    case Type::U32: return static_cast<float>(v.as_u());
    case Type::Bool: return v.as_b() ? 1.0f : 0.0f;
  }
  return 0.0f;
}

}  // namespace

std::vector<float> sample_trace_values(const Program& program, const ClusterOptions& options) {
  std::mt19937_64 rng(options.seed);
  const std::vector<float> uniforms = uniform_values(program, rng);
  // A smooth pattern stands in for textures: distinct per channel and component, so that
  // texture reads do not all look alike.
  const TextureLookup texture = [](int channel, int comp, float u, float v, float, bool) {
    return 0.5f + 0.5f * std::sin(6.2831853f * (3.1f * u + 1.7f * v) + 1.3f * static_cast<float>(channel * 4 + comp));
  };
  const size_t n = program.trace.size(), s_count = static_cast<size_t>(std::max(1, options.samples));
  std::vector<float> out(n * s_count);
  for (size_t s = 0; s < s_count; ++s) {
    const std::vector<Value> inputs = random_inputs(program, rng, uniforms);
    const std::vector<Value> values = interpret(program.graph, inputs, texture);
    for (size_t c = 0; c < n; ++c) {
      const NodeId id = program.trace[c];
      out[c * s_count + s] = as_float(values[id], program.graph[id].type);
    }
  }
  return out;
}

std::vector<size_t> cluster_representatives(const Program& program, size_t target, const ClusterOptions& options) {
  if (target == 0 || target >= program.trace.size())
    return cluster_representatives(std::vector<float>{}, program.trace.size(), target);
  return cluster_representatives(sample_trace_values(program, options), program.trace.size(), target);
}

std::vector<size_t> cluster_representatives(std::vector<float> x, size_t channels, size_t target) {
  const size_t n = channels;
  std::vector<size_t> chosen;
  if (target >= n) {
    for (size_t i = 0; i < n; ++i) chosen.push_back(i);
    return chosen;
  }
  if (target == 0) return chosen;
  if (x.empty() || x.size() % n != 0)
    throw std::runtime_error("cluster: the trace sampler gave " + std::to_string(x.size()) + " values for " +
                             std::to_string(n) + " channels (expected the same number of samples for each)");
  const size_t s_count = x.size() / n;

  // Centre and normalise each channel so a dot product is a correlation. Non-finite and
  // huge values are tamed first: one Inf would otherwise make every correlation NaN.
  std::vector<bool> flat(n, false);
  for (size_t c = 0; c < n; ++c) {
    float* v = &x[c * s_count];
    double mean = 0;
    for (size_t s = 0; s < s_count; ++s) {
      if (!std::isfinite(v[s])) v[s] = 0;
      v[s] = std::clamp(v[s], -1e6f, 1e6f);
      mean += v[s];
    }
    mean /= static_cast<double>(s_count);
    double norm = 0;
    for (size_t s = 0; s < s_count; ++s) {
      v[s] = static_cast<float>(v[s] - mean);
      norm += static_cast<double>(v[s]) * v[s];
    }
    norm = std::sqrt(norm);
    if (norm < 1e-12 * std::max(1.0, std::abs(mean))) {
      flat[c] = true;
      std::fill(v, v + s_count, 0.0f);
    } else {
      for (size_t s = 0; s < s_count; ++s) v[s] = static_cast<float>(v[s] / norm);
    }
  }
  // Channels constant over the samples form one cluster of their own.
  auto distance = [&](size_t a, size_t b) -> float {
    if (flat[a] || flat[b]) return flat[a] && flat[b] ? 0.0f : 1.0f;
    const float* va = &x[a * s_count];
    const float* vb = &x[b * s_count];
    float dot = 0;
    for (size_t s = 0; s < s_count; ++s) dot += va[s] * vb[s];
    return 1.0f - std::min(1.0f, std::abs(dot));
  };

  std::vector<float> nearest(n);
  std::vector<bool> taken(n, false);
  auto take = [&](size_t c) {
    chosen.push_back(c);
    taken[c] = true;
    for (size_t j = 0; j < n; ++j) nearest[j] = chosen.size() == 1 ? distance(j, c) : std::min(nearest[j], distance(j, c));
  };
  take(0);
  while (chosen.size() < target) {
    size_t best = n;
    for (size_t j = 0; j < n; ++j)
      if (!taken[j] && (best == n || nearest[j] > nearest[best])) best = j;
    take(best);
  }
  std::sort(chosen.begin(), chosen.end());
  return chosen;
}

}  // namespace st
