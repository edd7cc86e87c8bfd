// Tile scores (Laplacian pyramid, spectral-residual saliency) and the selection rule.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include "apps/lib/image/saliency.h"
#include "apps/lib/learn/tile_selection.h"

namespace st {
namespace {

std::vector<float> make_image(int w, int h, auto colour) {
  std::vector<float> img(size_t(3) * w * h);
  for (int c = 0; c < 3; ++c)
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) img[size_t(c) * w * h + size_t(y) * w + x] = colour(c, x, y);
  return img;
}

TEST(LaplacianScoresTest, ConstantTileScoresZeroEverywhere) {
  const auto img = make_image(32, 32, [](int, int, int) { return 0.4f; });
  double s[3];
  laplacian_scores({img, 32, 32}, s);
  for (double v : s) EXPECT_NEAR(v, 0.0, 1e-12);
}

TEST(LaplacianScoresTest, FineDetailScoresAtTheFinestLevelCoarseAtTheCoarsest) {
  const auto checker = make_image(64, 64, [](int, int x, int y) { return float((x + y) % 2); });
  const auto blobs = make_image(64, 64, [](int, int x, int y) { return float(((x / 16) + (y / 16)) % 2); });
  double fine[3], coarse[3];
  laplacian_scores({checker, 64, 64}, fine);
  laplacian_scores({blobs, 64, 64}, coarse);
  EXPECT_GT(fine[0], 10 * coarse[0]);  // a pixel checkerboard is all level-0 energy
  EXPECT_GT(coarse[2], 10 * fine[2]);  // 16-pixel squares live at level 4 (4x4 pixels there)
}

TEST(SaliencyTest, OddPatchStandsOutOfARegularPattern) {
  // Stripes everywhere except one flat bright square: the square is the salient thing.
  const int W = 160, H = 96;
  const auto img = make_image(W, H, [](int, int x, int y) {
    if (x >= 100 && x < 120 && y >= 40 && y < 60) return 1.0f;
    return 0.3f + 0.2f * float((x / 4) % 2);
  });
  const SaliencyMap map = spectral_residual_saliency({img, W, H});
  ASSERT_GT(map.width, 0);
  const double inside = map.mean_over(100, 40, 20, 20, W, H);
  const double elsewhere = map.mean_over(10, 10, 40, 40, W, H);
  EXPECT_GT(inside, 2 * elsewhere);
  for (float v : map.values) {
    EXPECT_GE(v, 0.0f);
    EXPECT_LE(v, 1.0f);
  }
}

std::vector<TileScores> synthetic_scores(size_t n) {
  std::vector<TileScores> s(n);
  for (size_t i = 0; i < n; ++i) {
    s[i].saliency = double(i % 37 + 1) / 37.0;
    s[i].laplacian[0] = double((i * 7) % 41 + 1) / 41.0;
    s[i].laplacian[1] = double((i * 11) % 43) / 43.0;
    s[i].laplacian[2] = double((i * 13) % 47) / 47.0;
    s[i].colour_variance = 0.1;
  }
  return s;
}

TEST(SelectTilesTest, DeterministicDistinctAndFillsTheBudget) {
  auto scores = synthetic_scores(400);
  const TileSelectionOptions options{40, 0.05, 7};
  const auto a = select_tiles(scores, options);
  EXPECT_EQ(a, select_tiles(scores, options));
  EXPECT_EQ(a.size(), 40u);
  EXPECT_EQ(std::set<size_t>(a.begin(), a.end()).size(), a.size());
  EXPECT_NE(a, select_tiles(scores, {40, 0.05, 8}));
}

// Tiles ranked by saliency alone (tile i scores i + 1); equal, tiny pyramid scores keep them valid.
std::vector<TileScores> saliency_ranked_scores(size_t n) {
  std::vector<TileScores> scores(n);
  for (size_t i = 0; i < n; ++i) {
    scores[i].saliency = double(i + 1);
    scores[i].laplacian[0] = scores[i].laplacian[1] = scores[i].laplacian[2] = 1e-3;
    scores[i].colour_variance = 0.1;
  }
  return scores;
}

TEST(SelectTilesTest, EachScoreDrawsFromItsTopQuarter) {
  // Only saliency is informative; the pyramid scores are equal and tiny (valid tiles).
  const std::vector<TileScores> scores = saliency_ranked_scores(200);
  const auto picked = select_tiles(scores, {40, 0.0, 3});
  ASSERT_EQ(picked.size(), 40u);
  // The first quarter comes from saliency: above its 75th percentile (index 149.25).
  for (size_t k = 0; k < 10; ++k) EXPECT_GT(picked[k], 149u) << "draw " << k;
}

TEST(SelectTilesTest, ConstantTilesAreFivePercentAndInvalidTilesNeverDrawn) {
  auto scores = synthetic_scores(300);
  for (size_t i = 0; i < 30; ++i) {  // 30 flat tiles: no variance, no pyramid energy
    scores[i] = TileScores{};
  }
  for (size_t i = 30; i < 60; ++i) {  // invalid but not constant (e.g. NaN-free but flat pyramid)
    scores[i].laplacian[0] = scores[i].laplacian[1] = scores[i].laplacian[2] = 0;
  }
  const auto picked = select_tiles(scores, {100, 0.05, 11});
  ASSERT_EQ(picked.size(), 100u);
  size_t constant = 0;
  for (size_t i : picked) {
    if (i < 30) ++constant;
    EXPECT_FALSE(i >= 30 && i < 60) << "invalid tile " << i << " drawn";
  }
  EXPECT_EQ(constant, 5u);
}

TEST(SelectTilesTest, UniformShareReachesTilesTheScoresNeverPick) {
  // Saliency ranks the tiles; the pyramid scores are equal. Without a uniform share every
  // score-driven draw comes from the top quarter; with half the budget uniform, tiles from
  // the bottom three quarters (and flat tiles) appear too.
  std::vector<TileScores> scores = saliency_ranked_scores(400);
  for (size_t i = 0; i < 40; ++i) scores[i] = TileScores{};  // flat: no variance, no pyramid energy
  auto low_picks = [&](double uniform) {
    TileSelectionOptions options{40, 0.0, 5};
    options.uniform_fraction = uniform;
    const auto picked = select_tiles(scores, options);
    EXPECT_EQ(picked.size(), 40u);
    return std::count_if(picked.begin(), picked.begin() + 10, [](size_t i) { return i < 300; });
  };
  EXPECT_EQ(low_picks(0.0), 0);
  EXPECT_GT(low_picks(0.5), 3);  // 20 uniform draws come first; ~3/4 of them fall below 300
}

TEST(SelectTilesTest, SmallPoolGivesEveryValidTile) {
  auto scores = synthetic_scores(12);
  scores[3].laplacian[0] = scores[3].laplacian[1] = scores[3].laplacian[2] = 0;
  const auto picked = select_tiles(scores, {50, 0.05, 1});
  EXPECT_EQ(picked.size(), 11u);
}

}  // namespace
}  // namespace st
