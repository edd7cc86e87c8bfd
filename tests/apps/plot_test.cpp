// The loss plot draws both curves inside the frame and survives missing values.
#include <gtest/gtest.h>

#include <cmath>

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

}  // namespace
}  // namespace st
