#include "apps/lib/plot.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

#include "runtime/image_io.h"

namespace st {
namespace {

using Rgb = std::array<float, 3>;
constexpr Rgb kBlue{0.12f, 0.35f, 0.80f}, kOrange{0.95f, 0.50f, 0.05f}, kGrey{0.85f, 0.85f, 0.85f},
    kBlack{0.1f, 0.1f, 0.1f};

// 3x5 glyphs, rows top to bottom, 3 bits per row (MSB = left column).
struct Glyph {
  char c;
  std::array<unsigned char, 5> rows;
};
constexpr Glyph kFont[] = {
    {'0', {7, 5, 5, 5, 7}}, {'1', {2, 6, 2, 2, 7}}, {'2', {7, 1, 7, 4, 7}}, {'3', {7, 1, 7, 1, 7}},
    {'4', {5, 5, 7, 1, 1}}, {'5', {7, 4, 7, 1, 7}}, {'6', {7, 4, 7, 5, 7}}, {'7', {7, 1, 1, 1, 1}},
    {'8', {7, 5, 7, 5, 7}}, {'9', {7, 5, 7, 1, 7}}, {'.', {0, 0, 0, 0, 2}}, {'-', {0, 0, 7, 0, 0}},
    {'e', {0, 7, 7, 4, 7}}, {'+', {0, 2, 7, 2, 0}}, {' ', {0, 0, 0, 0, 0}}};

class Canvas {
 public:
  Canvas(int w, int h) : img_{w, h, std::vector<float>(size_t(3) * w * h, 1.0f)} {}
  void set(int x, int y, const Rgb& c) {
    if (x < 0 || y < 0 || x >= img_.width || y >= img_.height) return;
    for (int k = 0; k < 3; ++k) img_.rgb[size_t(k) * img_.width * img_.height + size_t(y) * img_.width + x] = c[k];
  }
  void rect(int x0, int y0, int x1, int y1, const Rgb& c) {
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) set(x, y, c);
  }
  // Thick line by stamping squares along the segment.
  void line(double x0, double y0, double x1, double y1, const Rgb& c, int thickness = 2) {
    const int steps = int(std::max(std::abs(x1 - x0), std::abs(y1 - y0))) + 1;
    for (int i = 0; i <= steps; ++i) {
      const double t = double(i) / steps;
      const int x = int(std::lround(x0 + t * (x1 - x0))), y = int(std::lround(y0 + t * (y1 - y0)));
      rect(x - thickness / 2, y - thickness / 2, x + (thickness - 1) / 2, y + (thickness - 1) / 2, c);
    }
  }
  void text(int x, int y, const std::string& s, const Rgb& c, int scale = 2) {
    for (char ch : s) {
      for (const Glyph& g : kFont)
        if (g.c == ch)
          for (int r = 0; r < 5; ++r)
            for (int b = 0; b < 3; ++b)
              if (g.rows[r] & (4 >> b)) rect(x + b * scale, y + r * scale, x + b * scale + scale - 1, y + r * scale + scale - 1, c);
      x += 4 * scale;
    }
  }
  PlotImage take() { return std::move(img_); }

 private:
  PlotImage img_;
};

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

}  // namespace

PlotImage plot_loss_curves(const LossCurves& curves, int width, int height) {
  Canvas canvas(width, height);
  const int left = 70, right = width - 20, top = 20, bottom = height - 40;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto* series : {&curves.train, &curves.validation})
    for (double v : *series)
      if (std::isfinite(v) && v > 0) {
        lo = std::min(lo, std::log10(v));
        hi = std::max(hi, std::log10(v));
      }
  if (!std::isfinite(lo)) lo = -1, hi = 0;
  if (hi - lo < 1e-3) lo -= 0.5, hi += 0.5;
  const double pad = 0.05 * (hi - lo);  // keep the extremes off the frame
  lo -= pad, hi += pad;
  const size_t epochs = std::max(curves.train.size(), curves.validation.size());
  auto px = [&](size_t i) { return left + (epochs > 1 ? double(i) / double(epochs - 1) : 0.5) * (right - left); };
  auto py = [&](double v) { return bottom - (std::log10(v) - lo) / (hi - lo) * (bottom - top); };
  for (int k = 0; k <= 4; ++k) {
    const int y = int(top + k * (bottom - top) / 4.0);
    canvas.rect(left, y, right, y, kGrey);
  }
  canvas.rect(left, top, left, bottom, kBlack);
  canvas.rect(left, bottom, right, bottom, kBlack);
  for (const auto& [series, colour] : {std::pair{&curves.train, kBlue}, std::pair{&curves.validation, kOrange}}) {
    bool have_previous = false;
    double x_prev = 0, y_prev = 0;
    for (size_t i = 0; i < series->size(); ++i) {
      const double v = (*series)[i];
      if (!std::isfinite(v) || v <= 0) {
        have_previous = false;
        continue;
      }
      const double x = px(i), y = py(v);
      if (have_previous)
        canvas.line(x_prev, y_prev, x, y, colour);
      else
        canvas.rect(int(x) - 1, int(y) - 1, int(x) + 1, int(y) + 1, colour);
      x_prev = x, y_prev = y, have_previous = true;
    }
  }
  canvas.text(4, top, number(std::pow(10.0, hi)), kBlack);
  canvas.text(4, bottom - 10, number(std::pow(10.0, lo)), kBlack);
  canvas.text(left, bottom + 12, "1", kBlack);
  canvas.text(right - 24, bottom + 12, number(double(epochs)), kBlack);
  // Legend: a blue and an orange swatch (train, validation).
  canvas.rect(right - 60, top + 4, right - 44, top + 10, kBlue);
  canvas.rect(right - 30, top + 4, right - 14, top + 10, kOrange);
  return canvas.take();
}

void save_loss_plot(const std::string& path, const LossCurves& curves) {
  const PlotImage image = plot_loss_curves(curves);
  write_png_srgb(path, image.rgb.data(), image.width, image.height);
}

}  // namespace st
