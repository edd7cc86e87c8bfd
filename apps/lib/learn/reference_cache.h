// Reference (many-sample) renders cached on disk as EXR, keyed by everything that determines
// them: the scene hash (shader source, settings, textures), camera, time, image size, window,
// sample count, jitter sigma and RNG seed. Each entry is written atomically (write_exr writes
// a temporary file and renames it), so a killed run leaves either a complete entry or none;
// an entry that does not read back, or whose stored key differs, is rendered again.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "runtime/render.h"

namespace st {

struct ReferenceKey {
  std::string scene_hash;
  Camera camera;
  float time = 0;
  int image_width = 0, image_height = 0;
  int x0 = 0, y0 = 0, width = 0, height = 0;
  int spp = 0;
  float sigma = 0.5f;
  uint64_t seed = 0;
};

// Canonical one-line text of a key (floats with round-trip precision); stored in the file.
std::string reference_key_text(const ReferenceKey& key);

class ReferenceCache {
 public:
  explicit ReferenceCache(std::string directory);
  std::string path_for(const ReferenceKey& key) const;
  // True when a valid entry for `key` is on disk.
  bool contains(const ReferenceKey& key) const;
  // Colour planes (3 x width x height), clipped to [0, 1] as the reference implementation
  // saves its ground truth. Renders and stores the entry when absent or invalid.
  std::vector<float> get(const ReferenceKey& key, const Renderer& renderer, int threads, bool* rendered = nullptr);
  // Renders without storing (for keys that are checked but not kept).
  static Frame render(const ReferenceKey& key, const Renderer& renderer, int threads);

 private:
  std::string directory_;
};

}  // namespace st
