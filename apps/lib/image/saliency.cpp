#include "apps/lib/image/saliency.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>

namespace st {
namespace {

using Complex = std::complex<double>;

// In-place 1-D DFT of `n` values at stride `stride` (maps are small, so O(n^2) is fine and
// works for any size).
void dft(Complex* data, int n, int stride, bool inverse, std::vector<Complex>& scratch) {
  std::vector<Complex> twiddle(n);
  const double sign = inverse ? 1.0 : -1.0;
  for (int k = 0; k < n; ++k) twiddle[k] = std::polar(1.0, sign * 2.0 * std::numbers::pi * k / n);
  scratch.assign(n, Complex(0));
  for (int k = 0; k < n; ++k) {
    Complex sum(0);
    for (int j = 0; j < n; ++j) sum += data[size_t(j) * stride] * twiddle[(size_t(k) * j) % n];
    scratch[k] = inverse ? sum / double(n) : sum;
  }
  for (int k = 0; k < n; ++k) data[size_t(k) * stride] = scratch[k];
}

void dft2(std::vector<Complex>& grid, int w, int h, bool inverse) {
  std::vector<Complex> scratch;
  for (int y = 0; y < h; ++y) dft(grid.data() + size_t(y) * w, w, 1, inverse, scratch);
  for (int x = 0; x < w; ++x) dft(grid.data() + x, h, w, inverse, scratch);
}

std::vector<double> blur(const std::vector<double>& in, int w, int h, double sigma) {
  const int r = std::max(1, int(std::ceil(3 * sigma)));
  std::vector<double> k(2 * r + 1);
  double sum = 0;
  for (int i = -r; i <= r; ++i) sum += k[i + r] = std::exp(-0.5 * i * i / (sigma * sigma));
  for (double& v : k) v /= sum;
  std::vector<double> tmp(in.size()), out(in.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double s = 0;
      for (int i = -r; i <= r; ++i) s += k[i + r] * in[size_t(y) * w + std::clamp(x + i, 0, w - 1)];
      tmp[size_t(y) * w + x] = s;
    }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double s = 0;
      for (int i = -r; i <= r; ++i) s += k[i + r] * tmp[size_t(std::clamp(y + i, 0, h - 1)) * w + x];
      out[size_t(y) * w + x] = s;
    }
  return out;
}

}  // namespace

double SaliencyMap::mean_over(int x0, int y0, int w, int h, int image_width, int image_height) const {
  const int mx0 = std::clamp(int(std::floor(double(x0) * width / image_width)), 0, width - 1);
  const int my0 = std::clamp(int(std::floor(double(y0) * height / image_height)), 0, height - 1);
  const int mx1 = std::clamp(int(std::ceil(double(x0 + w) * width / image_width)), mx0 + 1, width);
  const int my1 = std::clamp(int(std::ceil(double(y0 + h) * height / image_height)), my0 + 1, height);
  double sum = 0;
  for (int y = my0; y < my1; ++y)
    for (int x = mx0; x < mx1; ++x) sum += values[size_t(y) * width + x];
  return sum / double((mx1 - mx0) * (my1 - my0));
}

SaliencyMap spectral_residual_saliency(const RgbView& image, const SaliencyOptions& options) {
  const int W = image.width, H = image.height;
  if (W <= 0 || H <= 0 || image.data.size() != size_t(3) * W * H)
    throw std::invalid_argument("saliency: expected a planar RGB image");
  const double scale = double(std::max(W, H)) / options.map_size;
  const int w = std::max(1, int(std::lround(W / std::max(scale, 1.0))));
  const int h = std::max(1, int(std::lround(H / std::max(scale, 1.0))));
  // Box downsampling of the grey image (mean of the three channels).
  std::vector<Complex> grid(size_t(w) * h, Complex(0));
  std::vector<int> counts(grid.size(), 0);
  const size_t plane = size_t(W) * H;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t cell = size_t(std::min(h - 1, y * h / H)) * w + std::min(w - 1, x * w / W);
      const size_t i = size_t(y) * W + x;
      double grey = (image.data[i] + image.data[plane + i] + image.data[2 * plane + i]) / 3.0;
      if (!std::isfinite(grey)) grey = 0;
      grid[cell] += grey;
      ++counts[cell];
    }
  for (size_t i = 0; i < grid.size(); ++i) grid[i] /= std::max(1, counts[i]);

  dft2(grid, w, h, false);
  std::vector<double> log_amp(grid.size()), phase(grid.size());
  for (size_t i = 0; i < grid.size(); ++i) {
    log_amp[i] = std::log(std::abs(grid[i]) + 1e-12);
    phase[i] = std::arg(grid[i]);
  }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double mean = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          mean += log_amp[size_t(std::clamp(y + dy, 0, h - 1)) * w + std::clamp(x + dx, 0, w - 1)];
      const size_t i = size_t(y) * w + x;
      grid[i] = std::polar(std::exp(log_amp[i] - mean / 9.0), phase[i]);
    }
  dft2(grid, w, h, true);
  std::vector<double> energy(grid.size());
  for (size_t i = 0; i < grid.size(); ++i) energy[i] = std::norm(grid[i]);
  energy = blur(energy, w, h, options.blur_sigma);

  SaliencyMap map{w, h, std::vector<float>(energy.size())};
  const auto [lo, hi] = std::minmax_element(energy.begin(), energy.end());
  const double range = *hi - *lo;
  for (size_t i = 0; i < energy.size(); ++i)
    map.values[i] = range > 0 ? float((energy[i] - *lo) / range) : 0.0f;
  return map;
}

}  // namespace st
