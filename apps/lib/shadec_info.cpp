// Placeholder until the owning issue lands: says so instead of pretending to work.
#include <cstdio>

#include "apps/lib/shadec_commands.h"

namespace st {

int shadec_info(int, char**) {
  std::fprintf(stderr, "shadec info: not implemented yet\n");
  return 2;
}

}  // namespace st
