// Plots drawn into an RGB buffer (no plotting library is available), with text in a small
// built-in pixel font: loss curves (training and validation loss per epoch on a log10 y axis),
// any curves y(x), and horizontal bar charts.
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
// of the labelled ones (the built-in font has the digits, the letters and the punctuation of
// source locations; other characters are left blank). Both axes have labelled ticks: 1, 2
// and 5 per decade on y, steps of 1, 2 or 5 times a power of ten on x.
struct PlotSeries {
  std::vector<double> x, y;  // same length; non-finite or non-positive y values leave gaps
  float r = 0, g = 0, b = 0;
  bool dashed = false;       // dashes along the drawn length
  int thickness = 2;
  std::string label;         // "" = not in the legend
};
// What the plot says about itself; "" leaves a part out. The font has no vertical text, so
// the y axis' label stands above the axis.
struct PlotLabels {
  std::string title, x, y;
};
PlotImage plot_series(const std::vector<PlotSeries>& series, const PlotLabels& labels = {}, int width = 800,
                      int height = 480);
void save_plot(const std::string& path, const PlotImage& image);

// plot_series' ticks. A log axis over [10^lo, 10^hi]: 1, 2 and 5 times the powers of ten
// inside it, or every multiple of the powers where that gives fewer than two; none when even
// those are fewer than two (a range inside one step: the plot then labels five even levels).
std::vector<double> log_ticks(double lo, double hi);
// A linear axis over [lo, hi]: the multiples of a step of 1, 2 or 5 times a power of ten
// that gives at most about six.
std::vector<double> linear_ticks(double lo, double hi);

// Horizontal bars from the top down, on a linear axis from 0 (the largest value is
// `bar_length` pixels long), each with its label to the left and its value to the right,
// under a title. The image is as wide as the longest label needs.
struct Bar {
  std::string label;
  double value = 0;  // non-finite or non-positive: no bar, the value is still written
};
PlotImage plot_bars(const std::vector<Bar>& bars, const std::string& title, int bar_length = 360);

// Paths in the box [x_lo, x_hi] x [y_lo, y_hi] drawn to scale (`width` pixels wide), each a
// polyline with a dot at its end, in the order given (later ones on top), with a legend of
// the labelled ones below the box.
struct PlotPath {
  std::vector<double> x, y;  // same length
  float r = 0, g = 0, b = 0;
  std::string label;         // "" = not in the legend
};
PlotImage plot_paths(const std::vector<PlotPath>& paths, double x_lo, double x_hi, double y_lo, double y_hi,
                     int width = 900);

// Writes the plot as a PNG (atomically, through runtime/image_io.h).
void save_loss_plot(const std::string& path, const LossCurves& curves);

}  // namespace st
