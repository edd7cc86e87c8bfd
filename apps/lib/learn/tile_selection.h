// Training-tile selection (paper Appendix C, docs/REPRODUCTION.md §16): candidate tiles of 1-spp
// renders are scored by a saliency map and by the mean |Laplacian| at pyramid levels 4, 2 and
// 0; a quarter of the budget is drawn per score, in that order (saliency, L4, L2, L0), from the
// top quarter of the non-zero scores with probability proportional to the normalised score
// (s - thr) / (max - thr); whatever a score cannot fill is drawn uniformly among the valid
// tiles left. About 5% of the budget are constant-colour tiles (zero colour variance), drawn
// first, uniformly. Tiles whose three pyramid scores are all zero are never drawn otherwise.
// An optional uniform share (not in the paper; the quick preset uses it) is drawn next,
// uniformly among all tiles, so that a small data set still sees the flat regions (sky,
// misses, fractal interiors) that fill much of a test frame.
// Everything is a pure function of the scores and the seed.
#pragma once

#include <cstdint>
#include <vector>

#include "apps/lib/image/metrics.h"
#include "apps/lib/image/saliency.h"

namespace st {

struct TileScores {
  double saliency = 0;
  double laplacian[3] = {0, 0, 0};  // mean |L| at pyramid levels 0, 2, 4 (0 = finest)
  double colour_variance = 0;       // mean over channels of the per-channel variance
};

// Mean |L| over pixels and channels at levels 0, 2 and 4 of the Laplacian pyramid of `tile`,
// built as scikit-image's pyramid_laplacian does (downscale 2, Gaussian sigma 2*2/6 = 0.667
// truncated at 4 sigma with reflected borders, bilinear resize by pixel centres, ceil sizes;
// a level below 1x1 repeats the last).
void laplacian_scores(const RgbView& tile, double out[3]);

// Scores of the tile [x0, x0+size)^2 of a 1-spp image with its saliency map.
TileScores score_tile(const RgbView& image, const SaliencyMap& saliency, int x0, int y0, int size);

struct TileSelectionOptions {
  int budget = 0;
  double constant_fraction = 0.05;
  uint64_t seed = 0;
  double uniform_fraction = 0;  // share of the budget drawn uniformly among all tiles
};

// Indices into `scores`, `budget` of them (fewer only when there are not enough valid tiles),
// in draw order.
std::vector<size_t> select_tiles(const std::vector<TileScores>& scores, const TileSelectionOptions& options);

}  // namespace st
