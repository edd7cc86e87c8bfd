// Atomic writes go to a temporary sibling of the target, renamed over it once complete. A
// process killed mid-write leaves its temporary behind (renders: megabytes), so making the
// next one also removes the temporaries of the same target whose process no longer runs.
#pragma once

#include <filesystem>

namespace st {

// ".NAME.tmpPID.EXT" beside `target` (the extension kept: image libraries pick the format
// from it), after removing ".NAME.tmpPID2..." files of dead processes.
std::filesystem::path temporary_sibling(const std::filesystem::path& target);

}  // namespace st
