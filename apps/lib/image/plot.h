// A loss-curve plot drawn into an RGB buffer (no plotting library is available): training
// and validation loss per epoch on a log10 y axis, with the axis range written in a small
// built-in pixel font.
#pragma once

#include <string>
#include <vector>

namespace st {

struct LossCurves {
  std::vector<double> train;       // one value per epoch
  std::vector<double> validation;  // same length (NaN where missing)
};

struct PlotImage {
  int width = 0, height = 0;
  std::vector<float> rgb;  // 3 planes (R, G, B), width*height each, in [0, 1]
};

// Training in blue, validation in orange, on a white background with a light grid.
PlotImage plot_loss_curves(const LossCurves& curves, int width = 640, int height = 400);

// Any number of curves y(x) on a log10 y axis, each with its colour and style, and a legend
// of the labelled ones (the built-in font has digits and a few letters: a B d e G i l n o p
// r R s S t u v x X).
struct PlotSeries {
  std::vector<double> x, y;  // same length; non-finite or non-positive y values leave gaps
  float r = 0, g = 0, b = 0;
  bool dashed = false;
  int thickness = 2;
  std::string label;         // "" = not in the legend
};
PlotImage plot_series(const std::vector<PlotSeries>& series, int width = 800, int height = 480);
void save_plot(const std::string& path, const PlotImage& image);

// Writes the plot as a PNG (atomically, through runtime/image_io.h).
void save_loss_plot(const std::string& path, const LossCurves& curves);

}  // namespace st
