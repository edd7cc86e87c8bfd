// The denoising dataset of one shader (paper Appendix C, §4.3; docs/REPRODUCTION.md §9-§13, §15-§16):
//  - tiles: cameras/times of the train and validation images from the settings and the seed;
//    each image rendered once at 1 spp (sigma = reference sigma) for scoring; tiles on a grid
//    of tile_size chosen by apps/lib/learn/tile_selection.h; the result stored as tiles.json;
//  - references: each tile rendered at S samples (sigma 0.5) through the ReferenceCache;
//  - inputs: every use renders the tile's window with the 16-pixel margin anew at 1 spp
//    (sigma 0.3) with a fresh seed; nothing of the input is stored.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "apps/lib/learn/denoise_config.h"
#include "apps/lib/learn/ranks.h"
#include "apps/lib/learn/reference_cache.h"
#include "apps/lib/learn/shader_setup.h"
#include "apps/lib/learn/task.h"

namespace st {

struct TileSpec {
  CameraSample view;
  int x0 = 0, y0 = 0;  // tile origin in image pixels
};

struct TileSet {
  std::vector<TileSpec> train, validation;
};

// Derives a 64-bit seed from the run seed and a purpose (stable across platforms).
uint64_t derive_seed(uint64_t seed, const std::string& purpose, uint64_t a = 0, uint64_t b = 0, uint64_t c = 0);

// Scores and selects the tiles (renders every candidate image once). Progress to `log`.
// Over several ranks each scores its share of the images; all select the same tiles.
TileSet select_dataset_tiles(const DenoiseScene& scene, const DenoiseConfig& config, int threads, std::ostream* log,
                             const Ranks& ranks = Ranks::world());

nlohmann::json tiles_to_json(const TileSet& tiles);
TileSet tiles_from_json(const nlohmann::json& j);  // throws on a malformed file

class DenoiseDataset {
 public:
  DenoiseDataset(const DenoiseScene& scene, const DenoiseConfig& config, TileSet tiles, std::string cache_dir,
                 int threads);
  // Loads every reference, rendering the missing ones (progress to `log`); over several
  // ranks each renders its share into the shared cache first.
  void prepare_references(std::ostream* log, const Ranks& ranks = Ranks::world());

  const TileSet& tiles() const { return tiles_; }
  int reference_spp() const { return spp_; }
  // The tile's target: 3 x T x T colour planes in [0, 1], the reference made into the task's
  // target (task.h; the reference itself for denoise).
  const std::vector<float>& reference(bool validation, size_t index) const;
  // The input window (T + 2 margin)^2 of tile `index` at 1 spp, sigma = the input sigma, with
  // the task's condition planes. Renders into `frame`, reusing its planes: a training loop
  // passes the same Frame every step and pays for the (large) trace allocation once.
  void render_input(bool validation, size_t index, uint64_t seed, bool with_trace, Frame& frame) const;
  // A plain 1-spp frame of training tile `index` itself (no margin), for whitening statistics.
  void render_statistics_frame(size_t index, uint64_t seed, Frame& frame) const;

 private:
  ReferenceKey key(const TileSpec& tile, bool validation, size_t index) const;
  // Each tile's condition over its input window and its target (task.h), from the references.
  void make_targets(bool validation, std::ostream* log);
  const DenoiseScene& scene_;
  DenoiseConfig config_;
  const Task& task_;
  TileSet tiles_;
  ReferenceCache cache_;
  int threads_;
  int spp_;
  std::vector<std::vector<float>> train_refs_, validation_refs_;
  std::vector<TaskCondition> train_conditions_, validation_conditions_;
};

}  // namespace st
