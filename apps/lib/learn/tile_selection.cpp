#include "apps/lib/learn/tile_selection.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace st {
namespace {

struct Plane {
  int w = 0, h = 0;
  std::vector<double> v;
  double at(int x, int y) const { return v[size_t(y) * w + x]; }
};

// scipy.ndimage's 'reflect' mode: d c b a | a b c d | d c b a.
int reflect(int i, int n) {
  if (n == 1) return 0;
  while (i < 0 || i >= n) i = i < 0 ? -i - 1 : 2 * n - i - 1;
  return i;
}

Plane gaussian(const Plane& in, double sigma) {
  const int r = int(4.0 * sigma + 0.5);
  std::vector<double> k(2 * r + 1);
  double sum = 0;
  for (int i = -r; i <= r; ++i) sum += k[i + r] = std::exp(-0.5 * i * i / (sigma * sigma));
  for (double& x : k) x /= sum;
  Plane tmp = in, out = in;
  for (int y = 0; y < in.h; ++y)
    for (int x = 0; x < in.w; ++x) {
      double s = 0;
      for (int i = -r; i <= r; ++i) s += k[i + r] * in.at(reflect(x + i, in.w), y);
      tmp.v[size_t(y) * in.w + x] = s;
    }
  for (int y = 0; y < in.h; ++y)
    for (int x = 0; x < in.w; ++x) {
      double s = 0;
      for (int i = -r; i <= r; ++i) s += k[i + r] * tmp.at(x, reflect(y + i, in.h));
      out.v[size_t(y) * in.w + x] = s;
    }
  return out;
}

// Bilinear resize to ceil(size / 2), sampling at pixel centres: src = 2 dst + 0.5.
Plane half(const Plane& in) {
  Plane out{(in.w + 1) / 2, (in.h + 1) / 2, {}};
  out.v.resize(size_t(out.w) * out.h);
  const double sx = double(in.w) / out.w, sy = double(in.h) / out.h;
  for (int y = 0; y < out.h; ++y)
    for (int x = 0; x < out.w; ++x) {
      const double fx = std::max(0.0, (x + 0.5) * sx - 0.5), fy = std::max(0.0, (y + 0.5) * sy - 0.5);
      const int x0 = std::min(int(fx), in.w - 1), y0 = std::min(int(fy), in.h - 1);
      const int x1 = std::min(x0 + 1, in.w - 1), y1 = std::min(y0 + 1, in.h - 1);
      const double ax = fx - x0, ay = fy - y0;
      out.v[size_t(y) * out.w + x] = (1 - ay) * ((1 - ax) * in.at(x0, y0) + ax * in.at(x1, y0)) +
                                     ay * ((1 - ax) * in.at(x0, y1) + ax * in.at(x1, y1));
    }
  return out;
}

double mean_abs_difference(const Plane& a, const Plane& b) {
  double s = 0;
  for (size_t i = 0; i < a.v.size(); ++i) s += std::abs(a.v[i] - b.v[i]);
  return s / double(a.v.size());
}

// Uniform double in [0, 1) from the raw bits of a fully specified engine (std distributions
// differ between standard libraries; this does not).
double uniform01(std::mt19937_64& rng) { return double(rng() >> 11) * (1.0 / 9007199254740992.0); }

// Draws up to `count` distinct indices with probability proportional to `weight` (entries
// <= 0 are never drawn), one after another without replacement.
std::vector<size_t> weighted_draw(std::vector<double> weight, size_t count, std::mt19937_64& rng) {
  std::vector<size_t> drawn;
  while (drawn.size() < count) {
    double total = 0;
    for (double w : weight) total += std::max(w, 0.0);
    if (total <= 0) break;
    double u = uniform01(rng) * total;
    size_t pick = weight.size();
    for (size_t i = 0; i < weight.size(); ++i) {
      if (weight[i] <= 0) continue;
      pick = i;
      if (u < weight[i]) break;
      u -= weight[i];
    }
    drawn.push_back(pick);
    weight[pick] = 0;
  }
  return drawn;
}

}  // namespace

void laplacian_scores(const RgbView& tile, double out[3]) {
  const size_t plane = size_t(tile.width) * tile.height;
  const double sigma = 2.0 * 2.0 / 6.0;
  double level_sum[5] = {0, 0, 0, 0, 0};
  for (int c = 0; c < 3; ++c) {
    Plane image{tile.width, tile.height, {}};
    image.v.resize(plane);
    for (size_t i = 0; i < plane; ++i) {
      const double v = tile.data[c * plane + i];
      image.v[i] = std::isfinite(v) ? v : 0.0;
    }
    Plane smoothed = gaussian(image, sigma);
    level_sum[0] += mean_abs_difference(image, smoothed);
    for (int level = 1; level <= 4; ++level) {
      const Plane resized = half(smoothed);
      smoothed = gaussian(resized, sigma);
      level_sum[level] += mean_abs_difference(resized, smoothed);
    }
  }
  out[0] = level_sum[0] / 3.0;
  out[1] = level_sum[2] / 3.0;
  out[2] = level_sum[4] / 3.0;
}

TileScores score_tile(const RgbView& image, const SaliencyMap& saliency, int x0, int y0, int size) {
  if (x0 < 0 || y0 < 0 || x0 + size > image.width || y0 + size > image.height || size <= 0)
    throw std::invalid_argument("score_tile: tile outside the image");
  const size_t in_plane = size_t(image.width) * image.height, plane = size_t(size) * size;
  std::vector<float> crop(3 * plane);
  TileScores s;
  for (int c = 0; c < 3; ++c) {
    double sum = 0, sum2 = 0;
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        const float v = image.data[c * in_plane + size_t(y0 + y) * image.width + x0 + x];
        crop[c * plane + size_t(y) * size + x] = v;
        sum += v;
        sum2 += double(v) * v;
      }
    const double mean = sum / double(plane);
    s.colour_variance += std::max(0.0, sum2 / double(plane) - mean * mean) / 3.0;
  }
  laplacian_scores({crop, size, size}, s.laplacian);
  s.saliency = saliency.mean_over(x0, y0, size, size, image.width, image.height);
  return s;
}

std::vector<size_t> select_tiles(const std::vector<TileScores>& scores, const TileSelectionOptions& options) {
  std::mt19937_64 rng(options.seed);
  const size_t n = scores.size();
  std::vector<bool> chosen(n, false), valid(n);
  for (size_t i = 0; i < n; ++i)
    valid[i] = scores[i].laplacian[0] > 0 || scores[i].laplacian[1] > 0 || scores[i].laplacian[2] > 0;
  std::vector<size_t> result;
  auto take = [&](size_t i) {
    chosen[i] = true;
    result.push_back(i);
  };
  const size_t budget = size_t(std::max(options.budget, 0));

  // Constant-colour tiles first, so they are a fixed share however the scores fall.
  std::vector<double> constant_weight(n, 0.0);
  size_t constant_count = 0;
  for (size_t i = 0; i < n; ++i)
    if (scores[i].colour_variance == 0) {
      constant_weight[i] = 1.0;
      ++constant_count;
    }
  const size_t n_constant = std::min(constant_count, size_t(std::lround(options.constant_fraction * budget)));
  for (size_t i : weighted_draw(constant_weight, n_constant, rng)) take(i);

  std::vector<double> any_left(n, 0.0);
  for (size_t i = 0; i < n; ++i) any_left[i] = !chosen[i] && (valid[i] || scores[i].colour_variance == 0) ? 1.0 : 0.0;
  const size_t n_uniform = std::min(budget - result.size(), size_t(std::lround(options.uniform_fraction * budget)));
  for (size_t i : weighted_draw(any_left, n_uniform, rng)) take(i);

  const size_t rest = budget - result.size();
  for (int score = 0; score < 4; ++score) {
    const size_t quota = rest / 4 + (size_t(score) < rest % 4 ? 1 : 0);
    std::vector<double> s(n, 0.0), nonzero;
    for (size_t i = 0; i < n; ++i) {
      if (chosen[i] || !valid[i]) continue;
      s[i] = score == 0 ? scores[i].saliency : scores[i].laplacian[3 - score];  // L4, L2, L0
      if (!std::isfinite(s[i]) || s[i] < 0) s[i] = 0;
      if (s[i] > 0) nonzero.push_back(s[i]);
    }
    if (nonzero.empty()) continue;
    std::sort(nonzero.begin(), nonzero.end());
    // 75th percentile with linear interpolation (numpy's default).
    const double pos = 0.75 * double(nonzero.size() - 1);
    const size_t lo = size_t(pos);
    const double thr = nonzero[lo] + (pos - lo) * (nonzero[std::min(lo + 1, nonzero.size() - 1)] - nonzero[lo]);
    const double top = nonzero.back();
    std::vector<double> weight(n, 0.0);
    for (size_t i = 0; i < n; ++i) {
      if (s[i] <= 0) continue;
      if (top > thr)
        weight[i] = s[i] > thr ? (s[i] - thr) / (top - thr) : 0.0;
      else
        weight[i] = s[i] >= thr ? 1.0 : 0.0;  // all top scores equal: uniform among them
    }
    for (size_t i : weighted_draw(weight, quota, rng)) take(i);
  }
  // Whatever the scores could not fill: uniform among the valid tiles left.
  std::vector<double> uniform(n, 0.0);
  for (size_t i = 0; i < n; ++i) uniform[i] = valid[i] && !chosen[i] ? 1.0 : 0.0;
  for (size_t i : weighted_draw(uniform, budget - result.size(), rng)) take(i);
  return result;
}

}  // namespace st
