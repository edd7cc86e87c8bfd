// The scalar reference interpreter: evaluates a Program's graph at one pixel, in plain
// C++ with the C library's math. It is the test oracle for the runtime's executor.
#pragma once

#include <functional>
#include <span>
#include <vector>

#include "compiler/ir.h"
#include "compiler/scalar_ops.h"

namespace st {

// Returns one component of iChannel<channel> at (u, v) for level of detail lod.
// fetch: texelFetch (u, v, lod are a texel and a level; ir.h, Op::Texture).
using TextureLookup = std::function<float(int channel, int component, float u, float v, float lod, bool fetch)>;

// Values of every node of `graph`; inputs[i] is the value of Program::inputs[i].
// A graph with Texture nodes needs `texture` (otherwise those nodes read 0).
std::vector<Value> interpret(const Graph& graph, std::span<const Value> inputs,
                             const TextureLookup& texture = {});

}  // namespace st
