#include "apps/lib/image/flip.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace st {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kQc = 0.7, kQf = 0.5, kPc = 0.4, kPt = 0.95, kFeatureWidth = 0.082;

using Vec3 = std::array<double, 3>;
using Planes = std::array<std::vector<double>, 3>;

// Linear sRGB <-> XYZ (D65), the matrices FLIP's description uses.
constexpr double kRgbToXyz[3][3] = {{10135552.0 / 24577794.0, 8788810.0 / 24577794.0, 4435075.0 / 24577794.0},
                                    {2613072.0 / 12288897.0, 8788810.0 / 12288897.0, 887015.0 / 12288897.0},
                                    {1425312.0 / 73733382.0, 8788810.0 / 73733382.0, 70074185.0 / 73733382.0}};
constexpr double kXyzToRgb[3][3] = {{3.241003232976358, -1.537398969488785, -0.498615881996363},
                                    {-0.969224252202516, 1.875929983695176, 0.041554226340085},
                                    {0.055639419851975, -0.204011206123910, 1.057148977187533}};

Vec3 mul(const double m[3][3], const Vec3& v) {
  return {m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2], m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
          m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2]};
}

const Vec3& white_xyz() {
  static const Vec3 white = mul(kRgbToXyz, Vec3{1, 1, 1});
  return white;
}

double srgb_to_linear(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }

Vec3 linear_rgb_to_ycxcz(const Vec3& rgb) {
  const Vec3 xyz = mul(kRgbToXyz, rgb);
  const Vec3& w = white_xyz();
  const double x = xyz[0] / w[0], y = xyz[1] / w[1], z = xyz[2] / w[2];
  return {116.0 * y - 16.0, 500.0 * (x - y), 200.0 * (y - z)};
}

Vec3 ycxcz_to_linear_rgb(const Vec3& ycc) {
  const double y = (ycc[0] + 16.0) / 116.0;
  const double x = ycc[1] / 500.0 + y, z = y - ycc[2] / 200.0;
  const Vec3& w = white_xyz();
  return mul(kXyzToRgb, Vec3{x * w[0], y * w[1], z * w[2]});
}

Vec3 linear_rgb_to_hunt_lab(const Vec3& rgb) {
  const Vec3 xyz = mul(kRgbToXyz, rgb);
  const Vec3& w = white_xyz();
  constexpr double delta = 6.0 / 29.0;
  auto f = [&](double t) {
    return t > delta * delta * delta ? std::cbrt(t) : t / (3.0 * delta * delta) + 4.0 / 29.0;
  };
  const double fx = f(xyz[0] / w[0]), fy = f(xyz[1] / w[1]), fz = f(xyz[2] / w[2]);
  const double l = 116.0 * fy - 16.0;
  // Hunt effect: chroma contrast falls with luminance.
  return {l, 0.01 * l * 500.0 * (fx - fy), 0.01 * l * 200.0 * (fy - fz)};
}

double hyab(const Vec3& a, const Vec3& b) {
  return std::abs(a[0] - b[0]) + std::hypot(a[1] - b[1], a[2] - b[2]);
}

// One separable term of a 2-D filter: weight * outer(kernel_x, kernel_y), radius r.
struct SeparableTerm {
  double weight;
  std::vector<double> kx, ky;
};

// Convolve one plane with a sum of separable terms, replicating edge pixels.
std::vector<double> convolve(const std::vector<double>& in, int w, int h, const std::vector<SeparableTerm>& terms) {
  std::vector<double> out(in.size(), 0.0), tmp(in.size());
  for (const SeparableTerm& t : terms) {
    const int r = int(t.kx.size() / 2);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        double s = 0;
        for (int k = -r; k <= r; ++k) s += t.kx[k + r] * in[size_t(y) * w + std::clamp(x - k, 0, w - 1)];
        tmp[size_t(y) * w + x] = s;
      }
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        double s = 0;
        for (int k = -r; k <= r; ++k) s += t.ky[k + r] * tmp[size_t(std::clamp(y - k, 0, h - 1)) * w + x];
        out[size_t(y) * w + x] += t.weight * s;
      }
  }
  return out;
}

// Contrast sensitivity filter of one opponent channel: sum_k a_k sqrt(pi/b_k)
// exp(-pi^2 d^2 / b_k), d in degrees, on a support of radius ceil(3 sqrt(b_max / 2pi^2) ppd),
// normalised to sum 1 over the 2-D support. Each Gaussian term is separable.
std::vector<SeparableTerm> csf_filter(const std::vector<std::pair<double, double>>& ab, double ppd) {
  constexpr double b_max = 0.04;
  const int r = int(std::ceil(3.0 * std::sqrt(b_max / (2.0 * kPi * kPi)) * ppd));
  std::vector<SeparableTerm> terms;
  double total = 0;
  for (auto [a, b] : ab) {
    SeparableTerm t{a * std::sqrt(kPi / b), {}, {}};
    double sum = 0;
    for (int i = -r; i <= r; ++i) {
      const double d = i / ppd;
      t.kx.push_back(std::exp(-kPi * kPi * d * d / b));
      sum += t.kx.back();
    }
    t.ky = t.kx;
    total += t.weight * sum * sum;
    terms.push_back(std::move(t));
  }
  for (SeparableTerm& t : terms) t.weight /= total;
  return terms;
}

// Edge (first derivative) or point (second derivative) detector along x, Gaussian along y;
// positive weights sum to 1 and negative to -1 over the 2-D kernel.
SeparableTerm feature_filter(bool points, double ppd) {
  const double sd = 0.5 * kFeatureWidth * ppd;
  const int r = int(std::ceil(3.0 * sd));
  std::vector<double> g, d;
  double g_sum = 0, pos = 0, neg = 0;
  for (int i = -r; i <= r; ++i) {
    const double e = std::exp(-double(i) * i / (2.0 * sd * sd));
    g.push_back(e);
    g_sum += e;
    d.push_back(points ? (double(i) * i / (sd * sd) - 1.0) * e : -double(i) * e);
    (d.back() > 0 ? pos : neg) += d.back();
  }
  for (double& v : d) v = v > 0 ? v / (pos * g_sum) : v / (-neg * g_sum);
  return {1.0, d, g};
}

double magnitude(const std::vector<double>& fx, const std::vector<double>& fy, size_t i) {
  return std::hypot(fx[i], fy[i]);
}

struct Prepared {
  std::vector<Vec3> lab;       // filtered, Hunt-adjusted CIELAB
  std::vector<double> edge_x, edge_y, point_x, point_y;
};

Prepared prepare(const RgbView& img, double ppd) {
  const int w = img.width, h = img.height;
  const size_t n = size_t(w) * h;
  Planes ycc;
  for (auto& p : ycc) p.resize(n);
  std::vector<double> luminance(n);
  for (size_t i = 0; i < n; ++i) {
    Vec3 rgb;
    for (int c = 0; c < 3; ++c) rgb[c] = srgb_to_linear(std::clamp(double(img.data[c * n + i]), 0.0, 1.0));
    const Vec3 v = linear_rgb_to_ycxcz(rgb);
    for (int c = 0; c < 3; ++c) ycc[c][i] = v[c];
    luminance[i] = (v[0] + 16.0) / 116.0;
  }
  static const std::vector<std::pair<double, double>> kCsf[3] = {
      {{1.0, 0.0047}}, {{1.0, 0.0053}}, {{34.1, 0.04}, {13.5, 0.025}}};
  Planes filtered;
  for (int c = 0; c < 3; ++c) filtered[c] = convolve(ycc[c], w, h, csf_filter(kCsf[c], ppd));
  Prepared p;
  p.lab.resize(n);
  for (size_t i = 0; i < n; ++i) {
    Vec3 rgb = ycxcz_to_linear_rgb({filtered[0][i], filtered[1][i], filtered[2][i]});
    for (double& v : rgb) v = std::clamp(v, 0.0, 1.0);
    p.lab[i] = linear_rgb_to_hunt_lab(rgb);
  }
  const SeparableTerm edge = feature_filter(false, ppd), point = feature_filter(true, ppd);
  const SeparableTerm edge_t{1.0, edge.ky, edge.kx}, point_t{1.0, point.ky, point.kx};
  p.edge_x = convolve(luminance, w, h, {edge});
  p.edge_y = convolve(luminance, w, h, {edge_t});
  p.point_x = convolve(luminance, w, h, {point});
  p.point_y = convolve(luminance, w, h, {point_t});
  return p;
}

}  // namespace

FlipResult flip_ldr(const RgbView& reference, const RgbView& test, double ppd) {
  if (reference.width != test.width || reference.height != test.height ||
      reference.data.size() != size_t(3) * reference.width * reference.height ||
      test.data.size() != reference.data.size())
    throw std::invalid_argument("flip: images must be planar RGB of one size");
  const Prepared r = prepare(reference, ppd), t = prepare(test, ppd);
  const double c_max = std::pow(hyab(linear_rgb_to_hunt_lab({0, 1, 0}), linear_rgb_to_hunt_lab({0, 0, 1})), kQc);
  const double pc_cmax = kPc * c_max;
  FlipResult result;
  const size_t n = r.lab.size();
  result.map.resize(n);
  double sum = 0;
  for (size_t i = 0; i < n; ++i) {
    const double power_hyab = std::pow(hyab(r.lab[i], t.lab[i]), kQc);
    const double colour = power_hyab < pc_cmax ? (kPt / pc_cmax) * power_hyab
                                               : kPt + (power_hyab - pc_cmax) / (c_max - pc_cmax) * (1.0 - kPt);
    const double edge_diff = std::abs(magnitude(r.edge_x, r.edge_y, i) - magnitude(t.edge_x, t.edge_y, i));
    const double point_diff = std::abs(magnitude(r.point_x, r.point_y, i) - magnitude(t.point_x, t.point_y, i));
    const double feature = std::pow(std::max(edge_diff, point_diff) / std::numbers::sqrt2, kQf);
    const double e = std::pow(colour, 1.0 - feature);
    result.map[i] = float(e);
    sum += e;
  }
  result.mean = n ? sum / double(n) : 0.0;
  return result;
}

}  // namespace st
