#include "compiler/passes/every_nth.h"

#include <string>

namespace st {

PassOutcome keep_every_nth(Program& program, int n) {
  if (n <= 1) return {0, "off (every_nth 1)"};
  size_t index = 0;
  const size_t stride = static_cast<size_t>(n);
  const size_t removed = filter_trace(program, [&](NodeId) { return index++ % stride == 0; });
  return {removed, "every " + std::to_string(n) + "th candidate"};
}

}  // namespace st
