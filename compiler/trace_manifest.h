// The trace manifest: for every trace channel, where its value came from, so that a person
// can ask "what is channel 137?". Derived from a Program alone; stored in EXR headers and
// printed by `shadec info --manifest`.
#pragma once

#include <string>
#include <vector>

#include "compiler/ir.h"

namespace st {

struct TraceChannel {
  int index = 0;            // position in Program::trace
  NodeId node = kNoNode;
  std::string source;       // "file:line:col"
  std::string variable;     // source variable with component, e.g. "col.x"; may be empty
  std::string op;           // op name, e.g. "Mul"
  int loop = -1;            // Program::loops index, -1 outside loops
  int iteration = 0;
  std::string loop_class;   // "iterative", "plain" or "" (set by the loop-class pass)
};

std::vector<TraceChannel> trace_manifest(const Program& program);

// One line per channel, tab separated: index source variable op loop iteration class.
std::string format_manifest(const std::vector<TraceChannel>& channels);
// Inverse of format_manifest; throws std::runtime_error on a malformed line.
std::vector<TraceChannel> parse_manifest(const std::string& text);

}  // namespace st
