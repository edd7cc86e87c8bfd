#include "apps/lib/image/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace st {
namespace {

void check_same_size(const RgbView& a, const RgbView& b, const char* metric) {
  const size_t expected = size_t(3) * size_t(a.width) * size_t(a.height);
  if (a.width != b.width || a.height != b.height || a.data.size() != expected ||
      b.data.size() != expected)
    throw std::invalid_argument(std::string(metric) + ": images must be planar RGB of one size (" +
                                std::to_string(a.width) + "x" + std::to_string(a.height) + " vs " +
                                std::to_string(b.width) + "x" + std::to_string(b.height) + ")");
}

// Summed-area table with a zero first row and column: sum over [x0,x1) x [y0,y1) in O(1).
class SummedArea {
 public:
  SummedArea(int w, int h) : w_(w), table_(size_t(w + 1) * (h + 1), 0.0) {}
  template <class F>
  void fill(int h, F value) {
    for (int y = 0; y < h; ++y) {
      double row = 0;
      for (int x = 0; x < w_; ++x) {
        row += value(x, y);
        at(x + 1, y + 1) = at(x + 1, y) + row;
      }
    }
  }
  double box(int x0, int y0, int x1, int y1) const {
    return at(x1, y1) - at(x0, y1) - at(x1, y0) + at(x0, y0);
  }

 private:
  double& at(int x, int y) { return table_[size_t(y) * (w_ + 1) + x]; }
  double at(int x, int y) const { return table_[size_t(y) * (w_ + 1) + x]; }
  int w_;
  std::vector<double> table_;
};

double ssim_channel(const float* a, const float* b, int w, int h, const SsimOptions& o) {
  SummedArea sa(w, h), sb(w, h), saa(w, h), sbb(w, h), sab(w, h);
  auto A = [&](int x, int y) { return double(a[size_t(y) * w + x]); };
  auto B = [&](int x, int y) { return double(b[size_t(y) * w + x]); };
  sa.fill(h, A);
  sb.fill(h, B);
  saa.fill(h, [&](int x, int y) { return A(x, y) * A(x, y); });
  sbb.fill(h, [&](int x, int y) { return B(x, y) * B(x, y); });
  sab.fill(h, [&](int x, int y) { return A(x, y) * B(x, y); });

  const int pad = (o.window - 1) / 2;
  const double np = double(o.window) * o.window;
  const double cov_norm = np / (np - 1.0);
  const double c1 = (o.k1 * o.data_range) * (o.k1 * o.data_range);
  const double c2 = (o.k2 * o.data_range) * (o.k2 * o.data_range);
  double total = 0;
  // Only pixels whose window lies inside the image survive skimage's crop, so the filter's
  // border mode never matters.
  for (int y = pad; y < h - pad; ++y)
    for (int x = pad; x < w - pad; ++x) {
      const int x0 = x - pad, y0 = y - pad, x1 = x0 + o.window, y1 = y0 + o.window;
      const double ux = sa.box(x0, y0, x1, y1) / np, uy = sb.box(x0, y0, x1, y1) / np;
      const double uxx = saa.box(x0, y0, x1, y1) / np, uyy = sbb.box(x0, y0, x1, y1) / np;
      const double uxy = sab.box(x0, y0, x1, y1) / np;
      const double vx = cov_norm * (uxx - ux * ux), vy = cov_norm * (uyy - uy * uy);
      const double vxy = cov_norm * (uxy - ux * uy);
      total += ((2 * ux * uy + c1) * (2 * vxy + c2)) / ((ux * ux + uy * uy + c1) * (vx + vy + c2));
    }
  return total / (double(w - 2 * pad) * double(h - 2 * pad));
}

}  // namespace

std::vector<float> quantize_8bit(std::span<const float> planes) {
  std::vector<float> out(planes.size());
  for (size_t i = 0; i < planes.size(); ++i) {
    const float v = std::isnan(planes[i]) ? 0.0f : std::clamp(planes[i], 0.0f, 1.0f);
    out[i] = std::round(v * 255.0f) / 255.0f;
  }
  return out;
}

double mean_squared_error(const RgbView& reference, const RgbView& test) {
  check_same_size(reference, test, "mse");
  double sum = 0;
  for (size_t i = 0; i < reference.data.size(); ++i) {
    const double d = double(reference.data[i]) - double(test.data[i]);
    sum += d * d;
  }
  return sum / double(reference.data.size());
}

double psnr(const RgbView& reference, const RgbView& test, double data_range) {
  check_same_size(reference, test, "psnr");
  const double mse = mean_squared_error(reference, test);
  if (mse == 0) return std::numeric_limits<double>::infinity();
  return 10.0 * std::log10(data_range * data_range / mse);
}

double ssim(const RgbView& reference, const RgbView& test, const SsimOptions& options) {
  check_same_size(reference, test, "ssim");
  if (options.window < 3 || options.window % 2 == 0)
    throw std::invalid_argument("ssim: the window must be odd and at least 3");
  if (reference.width < options.window || reference.height < options.window)
    throw std::invalid_argument("ssim: image smaller than the " + std::to_string(options.window) +
                                "x" + std::to_string(options.window) + " window");
  const size_t plane = size_t(reference.width) * reference.height;
  double sum = 0;
  for (int c = 0; c < 3; ++c)
    sum += ssim_channel(reference.data.data() + c * plane, test.data.data() + c * plane,
                        reference.width, reference.height, options);
  return sum / 3.0;
}

}  // namespace st
