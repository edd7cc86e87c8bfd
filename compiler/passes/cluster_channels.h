// The cluster subsampling strategy: channels that move together over pixels carry the same
// information. Each trace channel's values at a few hundred sample points come from the
// caller (a TraceSampler: the apps render real pixels of the shader's views) or, without
// one, from the reference interpreter at random input vectors (random fragCoord, ray
// directions, hit data, ...; uniforms fixed, textures a smooth procedural pattern); the
// distance between two channels is 1 − |correlation|. Greedy k-centre selection (start at the first channel, repeatedly add
// the channel farthest from every chosen one) yields exactly `target` representatives,
// returned in trace order.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "compiler/ir.h"

namespace st {

struct ClusterOptions {
  int samples = 256;
  uint64_t seed = 1;
};

// The values of every channel of program.trace (as float) at S sample points, channel-major:
// result[c * S + s], any S >= 1 the same for every channel.
using TraceSampler = std::function<std::vector<float>(const Program& program)>;

// The interpreter's sampler: `samples` random input vectors.
std::vector<float> sample_trace_values(const Program& program, const ClusterOptions& options = {});

// Positions into a trace of `channels` channels of the chosen representatives, from
// `values` as a TraceSampler returns them. Throws std::runtime_error when `values` is not
// a whole number of samples per channel.
std::vector<size_t> cluster_representatives(std::vector<float> values, size_t channels, size_t target);

// The same on the interpreter's samples of `program`.
std::vector<size_t> cluster_representatives(const Program& program, size_t target, const ClusterOptions& options = {});

}  // namespace st
