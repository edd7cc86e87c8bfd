#include "apps/lib/image/local_laplacian.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace st {
namespace {

struct Plane {
  int w = 0, h = 0;
  std::vector<float> v;
  Plane() = default;
  Plane(int width, int height) : w(width), h(height), v(size_t(width) * size_t(height), 0.0f) {}
};

std::string size_text(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

void check_plane(std::span<const float> plane, int width, int height, const char* fn) {
  if (width <= 0 || height <= 0)
    throw std::invalid_argument(std::string(fn) + ": the size must be positive (got " +
                                size_text(width, height) + ")");
  if (plane.size() != size_t(width) * size_t(height))
    throw std::invalid_argument(std::string(fn) + ": the plane has " +
                                std::to_string(plane.size()) + " values, expected " +
                                size_text(width, height));
}

// The (1,3,3,1)/8 taps at stride 2 along rows, then along columns. With the symmetric pad
// output i reads inputs 2i-1 .. 2i+2, the outer two clamped to the edge.
Plane down(const float* src, int w, int h) {
  const int ow = w / 2, oh = h / 2;
  Plane tmp(ow, h), out(ow, oh);
  for (int y = 0; y < h; ++y) {
    const float* s = src + size_t(y) * size_t(w);
    float* d = tmp.v.data() + size_t(y) * size_t(ow);
    for (int i = 0; i < ow; ++i) {
      const float a = s[std::max(2 * i - 1, 0)], b = s[2 * i], c = s[2 * i + 1];
      const float e = s[std::min(2 * i + 2, w - 1)];
      d[i] = (a + 3 * (b + c) + e) * 0.125f;
    }
  }
  for (int i = 0; i < oh; ++i) {
    const float* a = tmp.v.data() + size_t(std::max(2 * i - 1, 0)) * size_t(ow);
    const float* b = tmp.v.data() + size_t(2 * i) * size_t(ow);
    const float* c = b + ow;
    const float* e = tmp.v.data() + size_t(std::min(2 * i + 2, h - 1)) * size_t(ow);
    float* d = out.v.data() + size_t(i) * size_t(ow);
    for (int x = 0; x < ow; ++x) d[x] = (a[x] + 3 * (b[x] + c[x]) + e[x]) * 0.125f;
  }
  return out;
}

// Nearest x2 then (3 U(x) + U(x-1)) / 4 along rows and columns. At an odd output index both
// taps land on the same source pixel; at an even one 2i they are sources i and i-1 (i-1
// clamped to 0 by the pad).
Plane up(const Plane& p) {
  const int ow = 2 * p.w, oh = 2 * p.h;
  Plane tmp(ow, p.h), out(ow, oh);
  for (int y = 0; y < p.h; ++y) {
    const float* s = p.v.data() + size_t(y) * size_t(p.w);
    float* d = tmp.v.data() + size_t(y) * size_t(ow);
    for (int i = 0; i < p.w; ++i) {
      d[2 * i] = (3 * s[i] + s[std::max(i - 1, 0)]) * 0.25f;
      d[2 * i + 1] = s[i];
    }
  }
  for (int i = 0; i < p.h; ++i) {
    const float* s = tmp.v.data() + size_t(i) * size_t(ow);
    const float* prev = tmp.v.data() + size_t(std::max(i - 1, 0)) * size_t(ow);
    float* even = out.v.data() + size_t(2 * i) * size_t(ow);
    float* odd = even + ow;
    for (int x = 0; x < ow; ++x) {
      even[x] = (3 * s[x] + prev[x]) * 0.25f;
      odd[x] = s[x];
    }
  }
  return out;
}

std::vector<Plane> gaussian_pyramid(Plane base, int levels) {
  std::vector<Plane> pyr;
  pyr.reserve(size_t(levels));
  pyr.push_back(std::move(base));
  for (int j = 1; j < levels; ++j) {
    const Plane& prev = pyr.back();
    pyr.push_back(down(prev.v.data(), prev.w, prev.h));
  }
  return pyr;
}

void check_options(const RgbView& image, const LocalLaplacianOptions& o) {
  const char* fn = "local_laplacian";
  if (o.levels < 2)
    throw std::invalid_argument(std::string(fn) + ": levels must be at least 2 (got " +
                                std::to_string(o.levels) + ")");
  if (o.pyramid_levels < 1 || o.pyramid_levels > 30)
    throw std::invalid_argument(std::string(fn) + ": pyramid_levels must be in [1, 30] (got " +
                                std::to_string(o.pyramid_levels) + ")");
  if (!std::isfinite(o.alpha) || !std::isfinite(o.beta) || !(o.epsilon > 0) ||
      !std::isfinite(o.epsilon))
    throw std::invalid_argument(std::string(fn) +
                                ": alpha and beta must be finite and epsilon positive and finite");
  if (image.width <= 0 || image.height <= 0)
    throw std::invalid_argument(std::string(fn) + ": the image size must be positive (got " +
                                size_text(image.width, image.height) + ")");
  const int unit = 1 << (o.pyramid_levels - 1);
  if (image.width % unit != 0 || image.height % unit != 0)
    throw std::invalid_argument(std::string(fn) + ": width and height must be multiples of " +
                                std::to_string(unit) + " for " +
                                std::to_string(o.pyramid_levels) + " pyramid levels (got " +
                                size_text(image.width, image.height) + ")");
  const size_t expected = 3 * size_t(image.width) * size_t(image.height);
  if (image.data.size() != expected)
    throw std::invalid_argument(std::string(fn) + ": the image has " +
                                std::to_string(image.data.size()) +
                                " values, expected 3 planes of " +
                                size_text(image.width, image.height) + " = " +
                                std::to_string(expected));
}

}  // namespace

std::vector<float> local_laplacian_down(std::span<const float> plane, int width, int height) {
  check_plane(plane, width, height, "local_laplacian_down");
  if (width % 2 != 0 || height % 2 != 0)
    throw std::invalid_argument("local_laplacian_down: the size must be even (got " +
                                size_text(width, height) + ")");
  return down(plane.data(), width, height).v;
}

std::vector<float> local_laplacian_up(std::span<const float> plane, int width, int height) {
  check_plane(plane, width, height, "local_laplacian_up");
  Plane p(width, height);
  std::copy(plane.begin(), plane.end(), p.v.begin());
  return up(p).v;
}

std::vector<float> local_laplacian(const RgbView& image, const LocalLaplacianOptions& o) {
  check_options(image, o);
  const int w = image.width, h = image.height, J = o.pyramid_levels;
  const int steps = o.levels - 1;   // g_k = k / steps
  const int q_max = 256 * steps;    // grey quantised to 1/256 of a level step
  const size_t n = size_t(w) * size_t(h);
  const float* rgb[3] = {image.data.data(), image.data.data() + n, image.data.data() + 2 * n};

  Plane grey(w, h);
  std::vector<int> q(n);
  for (size_t i = 0; i < n; ++i) {
    const float g = 0.299f * rgb[0][i] + 0.587f * rgb[1][i] + 0.114f * rgb[2][i];
    grey.v[i] = g;
    const float scaled = std::floor(float(q_max) * g);
    // Compared as floats first so that a huge or NaN grey cannot overflow the int.
    q[i] = scaled >= float(q_max) ? q_max : scaled > 0 ? int(scaled) : 0;
  }
  // The detail term alpha f exp(-f^2/2) depends only on q - 256 k: tabulate it once.
  std::vector<float> detail(size_t(2 * q_max + 1));
  for (int d = -q_max; d <= q_max; ++d) {
    const double f = d / 256.0;
    detail[size_t(d + q_max)] = float(o.alpha * f * std::exp(-f * f / 2));
  }

  const std::vector<Plane> grey_pyr = gaussian_pyramid(grey, J);
  // Per level and pixel: the lower bracketing intensity level and the weight of the upper.
  std::vector<std::vector<int>> lower(static_cast<size_t>(J));
  std::vector<std::vector<float>> upper_weight(static_cast<size_t>(J));
  std::vector<Plane> out_pyr(static_cast<size_t>(J));
  for (int j = 0; j < J; ++j) {
    const Plane& g = grey_pyr[size_t(j)];
    lower[size_t(j)].resize(g.v.size());
    upper_weight[size_t(j)].resize(g.v.size());
    out_pyr[size_t(j)] = Plane(g.w, g.h);
    for (size_t i = 0; i < g.v.size(); ++i) {
      const float level = std::clamp(float(steps) * g.v[i], 0.0f, float(steps));
      const int k = std::min(int(level), steps - 1);
      lower[size_t(j)][i] = k;
      upper_weight[size_t(j)][i] = level - float(k);
    }
  }

  // One remapped image at a time: its pyramid is added into the output pyramid with the
  // interpolation weight each pixel gives it (zero unless k brackets that pixel's level).
  const float beta = float(o.beta);
  Plane remapped(w, h);
  for (int k = 0; k <= steps; ++k) {
    const float gk = float(double(k) / steps);
    const float* table = detail.data() + (q_max - 256 * k);
    for (size_t i = 0; i < n; ++i) remapped.v[i] = beta * (grey.v[i] - gk) + gk + table[q[i]];
    const std::vector<Plane> pyr = gaussian_pyramid(remapped, J);
    for (int j = 0; j < J; ++j) {
      const std::vector<float>* band = &pyr[size_t(j)].v;
      Plane lap;
      if (j + 1 < J) {
        lap = up(pyr[size_t(j + 1)]);
        for (size_t i = 0; i < lap.v.size(); ++i) lap.v[i] = pyr[size_t(j)].v[i] - lap.v[i];
        band = &lap.v;
      }
      const std::vector<int>& lo = lower[size_t(j)];
      const std::vector<float>& t = upper_weight[size_t(j)];
      std::vector<float>& acc = out_pyr[size_t(j)].v;
      for (size_t i = 0; i < acc.size(); ++i) {
        if (lo[i] == k) acc[i] += (1 - t[i]) * (*band)[i];
        else if (lo[i] + 1 == k) acc[i] += t[i] * (*band)[i];
      }
    }
  }

  Plane collapsed = std::move(out_pyr[size_t(J - 1)]);
  for (int j = J - 2; j >= 0; --j) {
    Plane u = up(collapsed);
    const std::vector<float>& lap = out_pyr[size_t(j)].v;
    for (size_t i = 0; i < u.v.size(); ++i) u.v[i] += lap[i];
    collapsed = std::move(u);
  }

  const float eps = float(o.epsilon);
  std::vector<float> out(3 * n);
  for (size_t i = 0; i < n; ++i) {
    const float scale = collapsed.v[i] / (grey.v[i] + eps);
    for (size_t c = 0; c < 3; ++c)
      out[c * n + i] = std::clamp((rgb[c][i] + eps) * scale, 0.0f, 1.0f);
  }
  return out;
}

}  // namespace st
