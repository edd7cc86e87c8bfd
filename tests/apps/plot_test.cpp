// The loss plot draws both curves inside the frame and survives missing values; dashed
// curves are dashed along their length; labels and tick labels are drawn.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "apps/lib/image/plot.h"

namespace st {
namespace {

size_t count_colour(const PlotImage& img, float r, float g, float b) {
  const size_t plane = size_t(img.width) * img.height;
  size_t n = 0;
  for (size_t i = 0; i < plane; ++i)
    if (std::abs(img.rgb[i] - r) < 0.02f && std::abs(img.rgb[plane + i] - g) < 0.02f &&
        std::abs(img.rgb[2 * plane + i] - b) < 0.02f)
      ++n;
  return n;
}

TEST(PlotTest, DrawsTrainingInBlueAndValidationInOrange) {
  LossCurves c{{0.1, 0.05, 0.02, 0.01}, {0.12, 0.07, NAN, 0.03}};
  const PlotImage img = plot_loss_curves(c, 320, 200);
  ASSERT_EQ(img.rgb.size(), size_t(3) * 320 * 200);
  EXPECT_GT(count_colour(img, 0.12f, 0.35f, 0.80f), 200u);  // blue line (+ legend swatch)
  EXPECT_GT(count_colour(img, 0.95f, 0.50f, 0.05f), 100u);  // orange segments around the gap
  for (float v : img.rgb) ASSERT_TRUE(v >= 0.0f && v <= 1.0f);
}

TEST(PlotTest, EmptyAndDegenerateCurvesStillGiveAnImage) {
  EXPECT_EQ(plot_loss_curves({}, 100, 80).rgb.size(), size_t(3) * 100 * 80);
  EXPECT_EQ(plot_loss_curves({{0.5}, {0.5}}, 100, 80).rgb.size(), size_t(3) * 100 * 80);
  EXPECT_EQ(plot_loss_curves({{0.0, -1.0, INFINITY}, {}}, 100, 80).rgb.size(), size_t(3) * 100 * 80);
}

// A dashed curve of two points is one segment: it must still show, as dashes.
TEST(PlotTest, DashedCurvesAreDashedAlongTheirLength) {
  const PlotSeries solid{{0, 1}, {0.1, 0.1}, 0.9f, 0.1f, 0.1f, false, 2, ""};
  PlotSeries dashed = solid;
  dashed.dashed = true;
  const size_t solid_pixels = count_colour(plot_series({solid}), 0.9f, 0.1f, 0.1f);
  const size_t dashed_pixels = count_colour(plot_series({dashed}), 0.9f, 0.1f, 0.1f);
  EXPECT_GT(solid_pixels, 1000u);
  EXPECT_GT(dashed_pixels, solid_pixels / 2);
  EXPECT_LT(dashed_pixels, solid_pixels * 3 / 4);
}

TEST(PlotTest, TicksFallOnRoundValues) {
  auto near = [](std::vector<double> got, std::vector<double> want) {
    ASSERT_EQ(got.size(), want.size());
    for (size_t i = 0; i < got.size(); ++i) EXPECT_NEAR(got[i], want[i], 1e-9 * std::abs(want[i])) << i;
  };
  near(log_ticks(std::log10(0.004), std::log10(0.03)), {0.005, 0.01, 0.02});
  near(log_ticks(std::log10(0.0031), std::log10(0.0052)), {0.004, 0.005});  // every multiple
  EXPECT_TRUE(log_ticks(std::log10(0.0031), std::log10(0.0032)).empty());
  near(linear_ticks(200, 2400), {500, 1000, 1500, 2000});
  near(linear_ticks(-5.2, 0), {-5, -4, -3, -2, -1, 0});
  near(linear_ticks(0, 0.7), {0, 0.2, 0.4, 0.6});
}

TEST(PlotTest, LabelsAreDrawn) {
  const PlotSeries s{{200, 2400}, {0.02, 0.004}, 0.12f, 0.35f, 0.80f, false, 2, ""};
  const size_t bare = count_colour(plot_series({s}), 0.1f, 0.1f, 0.1f);
  const size_t labelled = count_colour(plot_series({s}, {"title", "training step", "loss"}), 0.1f, 0.1f, 0.1f);
  EXPECT_GT(labelled, bare + 200);  // the three labels' glyphs
}

}  // namespace
}  // namespace st
