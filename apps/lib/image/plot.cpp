#include "apps/lib/image/plot.h"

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
    kBlack{0.1f, 0.1f, 0.1f}, kWhite{1, 1, 1};

// 3x5 glyphs, rows top to bottom, 3 bits per row (MSB = left column).
struct Glyph {
  char c;
  std::array<unsigned char, 5> rows;
};
constexpr Glyph kFont[] = {
    {'0', {7, 5, 5, 5, 7}}, {'1', {2, 6, 2, 2, 7}}, {'2', {7, 1, 7, 4, 7}}, {'3', {7, 1, 7, 1, 7}},
    {'4', {5, 5, 7, 1, 1}}, {'5', {7, 4, 7, 1, 7}}, {'6', {7, 4, 7, 5, 7}}, {'7', {7, 1, 1, 1, 1}},
    {'8', {7, 5, 7, 5, 7}}, {'9', {7, 5, 7, 1, 7}}, {'.', {0, 0, 0, 0, 2}}, {'-', {0, 0, 7, 0, 0}},
    {'e', {0, 7, 7, 4, 7}}, {'+', {0, 2, 7, 2, 0}}, {' ', {0, 0, 0, 0, 0}}, {'a', {0, 7, 1, 7, 7}},
    {'B', {6, 5, 6, 5, 6}}, {'d', {1, 1, 7, 5, 7}}, {'G', {7, 4, 5, 5, 7}}, {'i', {2, 0, 2, 2, 2}},
    {'l', {2, 2, 2, 2, 3}}, {'n', {0, 6, 5, 5, 5}}, {'o', {0, 7, 5, 5, 7}}, {'p', {0, 7, 5, 7, 4}},
    {'r', {0, 7, 4, 4, 4}}, {'R', {6, 5, 6, 5, 5}}, {'s', {0, 3, 4, 1, 6}}, {'S', {3, 4, 2, 1, 6}},
    {'t', {2, 7, 2, 2, 3}}, {'u', {0, 5, 5, 5, 7}}, {'v', {0, 5, 5, 5, 2}}, {'x', {0, 0, 5, 2, 5}},
    {'X', {5, 5, 2, 5, 5}}, {'=', {0, 7, 0, 7, 0}}, {':', {0, 2, 0, 2, 0}}, {'/', {1, 1, 2, 4, 4}},
    // The rest of the letters and the punctuation of source locations and variable names.
    {'b', {4, 4, 7, 5, 7}}, {'c', {0, 7, 4, 4, 7}}, {'f', {3, 2, 7, 2, 2}}, {'g', {0, 7, 5, 7, 1}},
    {'h', {4, 4, 7, 5, 5}}, {'j', {1, 0, 1, 1, 6}}, {'k', {4, 5, 6, 6, 5}}, {'m', {0, 7, 7, 5, 5}},
    {'q', {0, 7, 5, 3, 1}}, {'w', {0, 5, 5, 7, 7}}, {'y', {0, 5, 7, 1, 6}}, {'z', {0, 7, 2, 4, 7}},
    {'A', {2, 5, 7, 5, 5}}, {'C', {3, 4, 4, 4, 3}}, {'D', {6, 5, 5, 5, 6}}, {'E', {7, 4, 6, 4, 7}},
    {'F', {7, 4, 6, 4, 4}}, {'H', {5, 5, 7, 5, 5}}, {'I', {7, 2, 2, 2, 7}}, {'J', {1, 1, 1, 5, 2}},
    {'K', {5, 5, 6, 5, 5}}, {'L', {4, 4, 4, 4, 7}}, {'M', {5, 7, 7, 5, 5}}, {'N', {6, 5, 5, 5, 5}},
    {'O', {2, 5, 5, 5, 2}}, {'P', {6, 5, 6, 4, 4}}, {'Q', {2, 5, 5, 7, 3}}, {'T', {7, 2, 2, 2, 2}},
    {'U', {5, 5, 5, 5, 7}}, {'V', {5, 5, 5, 5, 2}}, {'W', {5, 5, 7, 7, 5}}, {'Y', {5, 5, 2, 2, 2}},
    {'Z', {7, 1, 2, 4, 7}}, {'_', {0, 0, 0, 0, 7}}, {'[', {3, 2, 2, 2, 3}}, {']', {6, 2, 2, 2, 6}},
    {'(', {1, 2, 2, 2, 1}}, {')', {4, 2, 2, 2, 4}}, {',', {0, 0, 0, 2, 4}}, {'#', {5, 7, 5, 7, 5}},
    {'*', {0, 5, 2, 5, 0}}, {'<', {1, 2, 4, 2, 1}}, {'>', {4, 2, 1, 2, 4}}, {'%', {5, 1, 2, 4, 5}},
    {'!', {2, 2, 2, 0, 2}}, {'?', {7, 1, 2, 0, 2}}, {';', {0, 2, 0, 2, 4}}, {'|', {2, 2, 2, 2, 2}},
    {'\'', {2, 2, 0, 0, 0}}};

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
  // Thick line by stamping squares along the segment. With `dash_phase`, dashed: the pattern
  // runs along the drawn length, carried over from segment to segment through the phase.
  void line(double x0, double y0, double x1, double y1, const Rgb& c, int thickness = 2, double* dash_phase = nullptr) {
    constexpr double kDash = 9, kPeriod = 15;
    const int steps = int(std::max(std::abs(x1 - x0), std::abs(y1 - y0))) + 1;
    const double length = std::hypot(x1 - x0, y1 - y0);
    for (int i = 0; i <= steps; ++i) {
      const double t = double(i) / steps;
      if (dash_phase && std::fmod(*dash_phase + t * length, kPeriod) >= kDash) continue;
      const int x = int(std::lround(x0 + t * (x1 - x0))), y = int(std::lround(y0 + t * (y1 - y0)));
      rect(x - thickness / 2, y - thickness / 2, x + (thickness - 1) / 2, y + (thickness - 1) / 2, c);
    }
    if (dash_phase) *dash_phase = std::fmod(*dash_phase + length, kPeriod);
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
  if (v == std::round(v) && std::abs(v) < 1e7)
    std::snprintf(buf, sizeof buf, "%.0f", v);  // step counts: 2000, not 2e+03
  else
    std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

}  // namespace

std::vector<double> log_ticks(double lo, double hi) {
  for (const std::vector<int>& mantissas : {std::vector<int>{1, 2, 5}, std::vector<int>{1, 2, 3, 4, 5, 6, 7, 8, 9}}) {
    std::vector<double> ticks;
    for (int e = int(std::floor(lo)); e <= int(std::ceil(hi)); ++e)
      for (int m : mantissas) {
        const double v = m * std::pow(10.0, e), l = std::log10(v);
        if (l >= lo && l <= hi) ticks.push_back(v);
      }
    if (ticks.size() >= 2) return ticks;
  }
  return {};
}

std::vector<double> linear_ticks(double lo, double hi) {
  const double rough = (hi - lo) / 6, power = std::pow(10.0, std::floor(std::log10(rough)));
  double step = 10 * power;
  for (double m : {1.0, 2.0, 5.0})
    if (m * power >= rough) {
      step = m * power;
      break;
    }
  std::vector<double> ticks;
  for (double k = std::ceil(lo / step - 1e-9); k * step <= hi + 1e-9 * step; ++k) ticks.push_back(k * step);  // no drift
  return ticks;
}

PlotImage plot_series(const std::vector<PlotSeries>& series, const PlotLabels& labels, int width, int height) {
  Canvas canvas(width, height);
  const int left = 70, right = width - 20;
  const int top = 20 + (labels.title.empty() ? 0 : 16) + (labels.y.empty() ? 0 : 14);
  const int bottom = height - (labels.x.empty() ? 40 : 54);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo, x_lo = lo, x_hi = -lo;
  for (const PlotSeries& s : series)
    for (size_t i = 0; i < s.y.size() && i < s.x.size(); ++i)
      if (std::isfinite(s.y[i]) && s.y[i] > 0 && std::isfinite(s.x[i])) {
        lo = std::min(lo, std::log10(s.y[i]));
        hi = std::max(hi, std::log10(s.y[i]));
        x_lo = std::min(x_lo, s.x[i]);
        x_hi = std::max(x_hi, s.x[i]);
      }
  if (!std::isfinite(lo)) lo = -1, hi = 0, x_lo = 0, x_hi = 1;
  if (hi - lo < 1e-3) lo -= 0.5, hi += 0.5;
  if (x_hi - x_lo <= 0) x_lo -= 0.5, x_hi += 0.5;
  const double pad = 0.05 * (hi - lo);  // keep the extremes off the frame
  lo -= pad, hi += pad;
  auto px = [&](double x) { return left + (x - x_lo) / (x_hi - x_lo) * (right - left); };
  auto py = [&](double v) { return bottom - (std::log10(v) - lo) / (hi - lo) * (bottom - top); };

  // Grid lines at labelled ticks: log ticks where the range holds two, else five even levels.
  std::vector<double> y_ticks = log_ticks(lo, hi);
  if (y_ticks.empty())
    for (int k = 0; k <= 4; ++k) y_ticks.push_back(std::pow(10.0, lo + k * (hi - lo) / 4));
  for (double v : y_ticks) {
    const int y = int(std::lround(py(v)));
    canvas.rect(left, y, right, y, kGrey);
    canvas.text(left - 6 - 8 * int(number(v).size()), y - 5, number(v), kBlack);
  }
  for (double v : linear_ticks(x_lo, x_hi)) {
    const int x = int(std::lround(px(v))), w = 8 * int(number(v).size());
    canvas.rect(x, bottom, x, bottom + 4, kBlack);
    canvas.text(std::clamp(x - w / 2, 0, width - w), bottom + 9, number(v), kBlack);
  }
  canvas.rect(left, top, left, bottom, kBlack);
  canvas.rect(left, bottom, right, bottom, kBlack);
  if (!labels.title.empty()) canvas.text(left, 8, labels.title, kBlack);
  if (!labels.y.empty()) canvas.text(4, top - 18, labels.y, kBlack);
  if (!labels.x.empty()) canvas.text((left + right) / 2 - 4 * int(labels.x.size()), bottom + 26, labels.x, kBlack);

  for (const PlotSeries& s : series) {
    const Rgb colour{s.r, s.g, s.b};
    bool have_previous = false;
    double x_prev = 0, y_prev = 0, dash_phase = 0;
    for (size_t i = 0; i < s.y.size() && i < s.x.size(); ++i) {
      const double v = s.y[i];
      if (!std::isfinite(v) || v <= 0 || !std::isfinite(s.x[i])) {
        have_previous = false;
        continue;
      }
      const double x = px(s.x[i]), y = py(v);
      if (have_previous)
        canvas.line(x_prev, y_prev, x, y, colour, s.thickness, s.dashed ? &dash_phase : nullptr);
      else
        canvas.rect(int(x) - 1, int(y) - 1, int(x) + 1, int(y) + 1, colour);
      x_prev = x, y_prev = y, have_previous = true;
    }
  }
  int legend_y = top + 4;
  for (const PlotSeries& s : series) {
    if (s.label.empty()) continue;
    const int x0 = right - 8 * int(s.label.size()) - 40;
    canvas.rect(x0 - 4, legend_y - 4, right - 2, legend_y + 12, kWhite);  // the legend over the grid
    double dash_phase = 0;
    canvas.line(x0, legend_y + 3, x0 + 26, legend_y + 3, Rgb{s.r, s.g, s.b}, std::max(1, s.thickness),
                s.dashed ? &dash_phase : nullptr);
    canvas.text(x0 + 32, legend_y - 2, s.label, kBlack);
    legend_y += 16;
  }
  return canvas.take();
}

PlotImage plot_bars(const std::vector<Bar>& bars, const std::string& title, int bar_length) {
  constexpr int kScale = 2, kChar = 4 * kScale, kRow = 18, kTop = 34, kGap = 10;
  size_t label_chars = 0, value_chars = 0;
  double top_value = 0;
  for (const Bar& b : bars) {
    label_chars = std::max(label_chars, b.label.size());
    value_chars = std::max(value_chars, number(b.value).size());
    if (std::isfinite(b.value)) top_value = std::max(top_value, b.value);
  }
  const int left = kGap + kChar * int(label_chars) + kGap;
  const int width = std::max(left + bar_length + kGap + kChar * int(value_chars) + kGap, kGap + kChar * int(title.size()) + kGap);
  const int height = kTop + kRow * int(bars.size()) + kGap;
  Canvas canvas(width, height);
  canvas.text(kGap, kGap, title, kBlack, kScale);
  canvas.rect(left, kTop - 4, left, height - kGap, kBlack);
  for (size_t i = 0; i < bars.size(); ++i) {
    const int y = kTop + kRow * int(i);
    const double v = bars[i].value;
    const int length = top_value > 0 && std::isfinite(v) && v > 0 ? int(std::lround(v / top_value * bar_length)) : 0;
    canvas.text(left - kGap - kChar * int(bars[i].label.size()), y + 2, bars[i].label, kBlack, kScale);
    if (length > 0) canvas.rect(left + 1, y, left + length, y + kRow - 5, kBlue);
    canvas.text(left + length + kGap, y + 2, number(v), kBlack, kScale);
  }
  return canvas.take();
}

PlotImage plot_paths(const std::vector<PlotPath>& paths, double x_lo, double x_hi, double y_lo, double y_hi,
                     int width) {
  const int margin = 10;
  const double scale = (width - 2 * margin) / (x_hi - x_lo);
  const int box_height = int(std::lround((y_hi - y_lo) * scale));
  int labelled = 0;
  for (const PlotPath& p : paths) labelled += !p.label.empty();
  Canvas canvas(width, box_height + 2 * margin + 16 * labelled + 4);
  auto px = [&](double x) { return margin + (x - x_lo) * scale; };
  auto py = [&](double y) { return margin + (y_hi - y) * scale; };
  canvas.rect(margin, margin, width - margin, margin, kGrey);
  canvas.rect(margin, margin + box_height, width - margin, margin + box_height, kGrey);
  canvas.rect(margin, margin, margin, margin + box_height, kGrey);
  canvas.rect(width - margin, margin, width - margin, margin + box_height, kGrey);
  int legend_y = box_height + 2 * margin + 2;
  for (const PlotPath& p : paths) {
    const Rgb colour{p.r, p.g, p.b};
    for (size_t i = 1; i < p.x.size() && i < p.y.size(); ++i)
      canvas.line(px(p.x[i - 1]), py(p.y[i - 1]), px(p.x[i]), py(p.y[i]), colour, 1);
    if (!p.x.empty() && p.y.size() == p.x.size()) {
      const int x = int(px(p.x.back())), y = int(py(p.y.back()));
      canvas.rect(x - 2, y - 2, x + 2, y + 2, colour);
    }
    if (p.label.empty()) continue;
    canvas.rect(margin, legend_y + 4, margin + 20, legend_y + 6, colour);
    canvas.text(margin + 26, legend_y, p.label, kBlack);
    legend_y += 16;
  }
  return canvas.take();
}

PlotImage plot_loss_curves(const LossCurves& curves, int width, int height) {
  std::vector<PlotSeries> series(2);
  const Rgb colours[2] = {kBlue, kOrange};
  const std::vector<double>* values[2] = {&curves.train, &curves.validation};
  for (int k = 0; k < 2; ++k) {
    series[k].y = *values[k];
    for (size_t i = 0; i < values[k]->size(); ++i) series[k].x.push_back(double(i + 1));
    series[k].r = colours[k][0], series[k].g = colours[k][1], series[k].b = colours[k][2];
  }
  series[0].label = "train";
  series[1].label = "val";
  return plot_series(series, {"", "epoch", "loss"}, width, height);
}

void save_plot(const std::string& path, const PlotImage& image) {
  // Plots are drawn (and anti-aliased) in linear colour.
  std::vector<float> display(image.rgb.size());
  for (size_t i = 0; i < display.size(); ++i) display[i] = linear_to_srgb(image.rgb[i]);
  write_display_png(path, display.data(), image.width, image.height);
}

void save_loss_plot(const std::string& path, const LossCurves& curves) { save_plot(path, plot_loss_curves(curves)); }

}  // namespace st
