// Placeholder until the owning issue lands: says so instead of pretending to work.
#include <cstdio>

#include "apps/lib/shadec_commands.h"

namespace st {

int shadec_render(int, char**) {
  std::fprintf(stderr, "shadec render: not implemented yet\n");
  return 2;
}

}  // namespace st
