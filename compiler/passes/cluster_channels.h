// The cluster subsampling strategy: channels that move together over pixels carry the same
// information. Each trace channel is evaluated with the reference interpreter at a few
// hundred random input vectors (random fragCoord, ray directions, hit data, ...; uniforms
// fixed, textures a smooth procedural pattern); the distance between two channels is
// 1 − |correlation|. Greedy k-centre selection (start at the first channel, repeatedly add
// the channel farthest from every chosen one) yields exactly `target` representatives,
// returned in trace order.
#pragma once

#include <cstdint>
#include <vector>

#include "compiler/ir.h"

namespace st {

struct ClusterOptions {
  int samples = 256;
  uint64_t seed = 1;
};

// Values of every trace channel (as float) at `samples` random input vectors,
// channel-major: result[c * samples + s].
std::vector<float> sample_trace_values(const Program& program, const ClusterOptions& options = {});

// Positions into Program::trace of the chosen representatives.
std::vector<size_t> cluster_representatives(const Program& program, size_t target, const ClusterOptions& options = {});

}  // namespace st
