// Local Laplacian sharpening (the paper §5.3 post-processing target) against its definition
// computed the slow way here: every remapped image's full Laplacian pyramid in double,
// interpolated with explicit bracketing loops, with 2-D kernels written out tap by tap.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "apps/lib/image/local_laplacian.h"
#include "tests/apps/test_noise.h"

namespace st {
namespace {

constexpr double kPi = 3.14159265358979323846;

using testing_images::noise;

// A test image: smooth colour gradients plus noise of the given amplitude, within [0, 1].
std::vector<float> test_image(int w, int h, float amplitude, uint32_t seed) {
  const size_t n = size_t(w * h);
  std::vector<float> img = noise(3 * n, seed);
  for (size_t c = 0; c < 3; ++c)
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const double base = 0.5 + 0.35 * std::sin(2 * kPi * (x / double(w) + double(c) / 3)) *
                                      std::cos(2 * kPi * y / double(h));
        float& v = img[c * n + size_t(y * w + x)];
        v = float(std::clamp(base + amplitude * (v - 0.5), 0.0, 1.0));
      }
  return img;
}

struct Img {
  int w = 0, h = 0;
  std::vector<double> v;
  Img(int width, int height) : w(width), h(height), v(size_t(width * height), 0.0) {}
  double& at(int x, int y) { return v[size_t(y * w + x)]; }
  double at(int x, int y) const { return v[size_t(y * w + x)]; }
};

// numpy 'symmetric' pad of one pixel: index -1 reads 0, index n reads n - 1.
int pad(int i, int n) { return i < 0 ? 0 : i >= n ? n - 1 : i; }

Img ref_down(const Img& in) {
  const double k[4] = {1, 3, 3, 1};
  Img out(in.w / 2, in.h / 2);
  for (int y = 0; y < out.h; ++y)
    for (int x = 0; x < out.w; ++x) {
      double s = 0;
      for (int b = 0; b < 4; ++b)
        for (int a = 0; a < 4; ++a)
          s += k[a] * k[b] * in.at(pad(2 * x - 1 + a, in.w), pad(2 * y - 1 + b, in.h));
      out.at(x, y) = s / 64;
    }
  return out;
}

Img ref_up(const Img& in) {
  Img nearest(2 * in.w, 2 * in.h);
  for (int y = 0; y < nearest.h; ++y)
    for (int x = 0; x < nearest.w; ++x) nearest.at(x, y) = in.at(x / 2, y / 2);
  // kernel[b][a] weighs nearest(x - 1 + a, y - 1 + b): 9 on (x, y), 1 on (x - 1, y - 1).
  const double kernel[2][2] = {{1, 3}, {3, 9}};
  Img out(nearest.w, nearest.h);
  for (int y = 0; y < out.h; ++y)
    for (int x = 0; x < out.w; ++x) {
      double s = 0;
      for (int b = 0; b < 2; ++b)
        for (int a = 0; a < 2; ++a)
          s += kernel[b][a] * nearest.at(std::max(x - 1 + a, 0), std::max(y - 1 + b, 0));
      out.at(x, y) = s / 16;
    }
  return out;
}

std::vector<Img> ref_gaussian_pyramid(const Img& base, int levels) {
  std::vector<Img> p{base};
  for (int j = 1; j < levels; ++j) p.push_back(ref_down(p.back()));
  return p;
}

std::vector<Img> ref_laplacian_pyramid(const Img& base, int levels) {
  const std::vector<Img> g = ref_gaussian_pyramid(base, levels);
  std::vector<Img> l;
  for (int j = 0; j + 1 < levels; ++j) {
    Img band = g[size_t(j)];
    const Img u = ref_up(g[size_t(j + 1)]);
    for (size_t i = 0; i < band.v.size(); ++i) band.v[i] -= u.v[i];
    l.push_back(band);
  }
  l.push_back(g.back());
  return l;
}

// The filter by its definition, without the final clip when `clip` is false.
std::vector<double> reference(const std::vector<float>& rgb, int w, int h,
                              const LocalLaplacianOptions& o, bool clip = true) {
  const size_t n = size_t(w * h);
  const int K = o.levels, J = o.pyramid_levels, steps = K - 1;
  Img grey(w, h);
  std::vector<int> q(n);
  for (size_t i = 0; i < n; ++i) {
    // Computed in float as the filter does, so that floor() below cuts at the same places.
    const float g = 0.299f * rgb[i] + 0.587f * rgb[n + i] + 0.114f * rgb[2 * n + i];
    grey.v[i] = g;
    q[i] = std::clamp(int(std::floor(float(256 * steps) * g)), 0, 256 * steps);
  }
  std::vector<std::vector<Img>> lap;  // lap[k][j]
  for (int k = 0; k < K; ++k) {
    const double gk = double(k) / steps;
    Img r(w, h);
    for (size_t i = 0; i < n; ++i) {
      const double f = (q[i] - 256.0 * k) / 256.0;
      r.v[i] = o.beta * (grey.v[i] - gk) + gk + o.alpha * f * std::exp(-f * f / 2);
    }
    lap.push_back(ref_laplacian_pyramid(r, J));
  }
  const std::vector<Img> gp = ref_gaussian_pyramid(grey, J);
  std::vector<Img> out;
  for (int j = 0; j < J; ++j) {
    Img level = gp[size_t(j)];
    for (int y = 0; y < level.h; ++y)
      for (int x = 0; x < level.w; ++x) {
        const double l = std::clamp(steps * gp[size_t(j)].at(x, y), 0.0, double(steps));
        const int k = std::min(int(std::floor(l)), steps - 1);
        const double t = l - k;
        level.at(x, y) = (1 - t) * lap[size_t(k)][size_t(j)].at(x, y) +
                         t * lap[size_t(k + 1)][size_t(j)].at(x, y);
      }
    out.push_back(level);
  }
  Img collapsed = out.back();
  for (int j = J - 2; j >= 0; --j) {
    Img u = ref_up(collapsed);
    for (size_t i = 0; i < u.v.size(); ++i) u.v[i] += out[size_t(j)].v[i];
    collapsed = u;
  }
  std::vector<double> result(3 * n);
  for (size_t c = 0; c < 3; ++c)
    for (size_t i = 0; i < n; ++i) {
      const double v = collapsed.v[i] * (rgb[c * n + i] + o.epsilon) / (grey.v[i] + o.epsilon);
      result[c * n + i] = clip ? std::clamp(v, 0.0, 1.0) : v;
    }
  return result;
}

double max_abs_diff(const std::vector<float>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double m = 0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

double grey_std(const std::vector<float>& rgb, size_t n) {
  double sum = 0, sum2 = 0;
  for (size_t i = 0; i < n; ++i) {
    const double g = 0.299 * rgb[i] + 0.587 * rgb[n + i] + 0.114 * rgb[2 * n + i];
    sum += g;
    sum2 += g * g;
  }
  const double mean = sum / double(n);
  return std::sqrt(sum2 / double(n) - mean * mean);
}

TEST(LocalLaplacian, DownUsesTheEdgeRepeatingPadAndThe1331Kernel) {
  // Rows 1 2 4 8 pad to 1 1 2 4 8 8: outputs (4*1 + 3*2 + 4) / 8 and (2 + 3*4 + 4*8) / 8.
  const std::vector<float> img = {1, 2, 4, 8, 1, 2, 4, 8};
  const std::vector<float> out = local_laplacian_down(img, 4, 2);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_NEAR(out[0], 1.75, 1e-6);
  EXPECT_NEAR(out[1], 5.75, 1e-6);
}

TEST(LocalLaplacian, UpPutsTheNineOnThePixelAndTheOneOnItsUpperLeftNeighbour) {
  std::vector<float> delta(9, 0.0f);
  delta[4] = 1;  // source (1, 1) -> nearest block (2..3, 2..3)
  const std::vector<float> out = local_laplacian_up(delta, 3, 3);
  ASSERT_EQ(out.size(), 36u);
  auto at = [&](int x, int y) { return out[size_t(y * 6 + x)]; };
  EXPECT_NEAR(at(2, 2), 9.0 / 16, 1e-7);   // only itself inside the block
  EXPECT_NEAR(at(3, 2), 12.0 / 16, 1e-7);  // itself and its left neighbour
  EXPECT_NEAR(at(3, 3), 1.0, 1e-7);
  EXPECT_NEAR(at(4, 4), 1.0 / 16, 1e-7);   // the block only as the diagonal neighbour
  EXPECT_NEAR(at(4, 3), 4.0 / 16, 1e-7);   // left (3) and upper-left (1)
  EXPECT_NEAR(at(1, 1), 0.0, 1e-7);
  // At the top-left corner the pad repeats row and column 0.
  const std::vector<float> corner = local_laplacian_up(std::vector<float>{1, 0, 0, 0}, 2, 2);
  EXPECT_NEAR(corner[0], 1.0, 1e-7);
}

TEST(LocalLaplacian, MatchesTheDefinitionWithSevenLevels) {
  const LocalLaplacianOptions o;
  for (const auto& [w, h] : {std::pair{64, 64}, std::pair{128, 64}}) {
    const std::vector<float> img = test_image(w, h, 0.3f, uint32_t(w));
    EXPECT_LT(max_abs_diff(local_laplacian({img, w, h}, o), reference(img, w, h, o)), 2e-6)
        << w << "x" << h;
  }
}

TEST(LocalLaplacian, MatchesTheDefinitionWithFewerLevelsAndOtherParameters) {
  LocalLaplacianOptions three;
  three.pyramid_levels = 3;
  const std::vector<float> small = test_image(16, 16, 0.5f, 3);
  EXPECT_LT(max_abs_diff(local_laplacian({small, 16, 16}, three), reference(small, 16, 16, three)),
            2e-6);

  LocalLaplacianOptions other;
  other.alpha = 0.4;
  other.beta = 0.7;
  other.epsilon = 0.05;
  other.levels = 5;
  other.pyramid_levels = 4;
  const std::vector<float> img = test_image(40, 24, 0.4f, 4);
  EXPECT_LT(max_abs_diff(local_laplacian({img, 40, 24}, other), reference(img, 40, 24, other)),
            2e-6);

  LocalLaplacianOptions flat;
  flat.pyramid_levels = 1;
  EXPECT_LT(max_abs_diff(local_laplacian({small, 16, 16}, flat), reference(small, 16, 16, flat)),
            2e-6);
}

TEST(LocalLaplacian, AlphaZeroBetaOneCollapsesBackToTheInput) {
  // Every remapped image is then grey itself, so the output pyramid is grey's and collapses
  // back to it: out = grey (RGB + eps) / (grey + eps), which is RGB where R = G = B.
  LocalLaplacianOptions o;
  o.alpha = 0;
  const int w = 128, h = 64;
  const size_t n = size_t(w * h);
  const std::vector<float> img = test_image(w, h, 0.6f, 5);
  const std::vector<float> out = local_laplacian({img, w, h}, o);
  ASSERT_EQ(out.size(), img.size());
  double m = 0;
  for (size_t i = 0; i < n; ++i) {
    const double g = 0.299f * img[i] + 0.587f * img[n + i] + 0.114f * img[2 * n + i];
    for (size_t c = 0; c < 3; ++c) {
      const double expected = g * (img[c * n + i] + o.epsilon) / (g + o.epsilon);
      m = std::max(m, std::abs(out[c * n + i] - std::clamp(expected, 0.0, 1.0)));
    }
  }
  EXPECT_LT(m, 1e-5);

  std::vector<float> grey_img(3 * n);
  for (size_t c = 0; c < 3; ++c)
    std::copy(img.begin(), img.begin() + std::ptrdiff_t(n),
              grey_img.begin() + std::ptrdiff_t(c * n));
  const std::vector<float> grey_out = local_laplacian({grey_img, w, h}, o);
  m = 0;
  for (size_t i = 0; i < grey_img.size(); ++i)
    m = std::max(m, double(std::abs(grey_out[i] - grey_img[i])));
  EXPECT_LT(m, 1e-5);
}

TEST(LocalLaplacian, IncreasesTheContrastOfAFineLowContrastTexture) {
  const int w = 64, h = 64;
  const size_t n = size_t(w * h);
  std::vector<float> img(3 * n);
  for (size_t c = 0; c < 3; ++c)
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        img[c * n + size_t(y * w + x)] =
            float(0.45 + 0.05 * double(c) +
                  0.02 * std::sin(2 * kPi * x / 4.0) * std::sin(2 * kPi * y / 4.0));
  const std::vector<float> out = local_laplacian({img, w, h});
  EXPECT_GT(grey_std(out, n), 1.5 * grey_std(img, n));
}

TEST(LocalLaplacian, OutputStaysInTheUnitRange) {
  const int w = 64, h = 64;
  const size_t n = size_t(w * h);
  // Saturated colours and hard edges, where the unclipped definition leaves [0, 1].
  std::vector<float> img = noise(3 * n, 6);
  for (float& v : img) v = v < 0.5f ? 0.02f * v : 1.0f - 0.02f * (1.0f - v);
  for (size_t i = 0; i < n; ++i)
    if ((i / 8 + i / (8 * w)) % 2 == 0) img[i] = 0;  // blocks without red
  const LocalLaplacianOptions o;
  const std::vector<double> unclipped = reference(img, w, h, o, false);
  ASSERT_TRUE(
      std::any_of(unclipped.begin(), unclipped.end(), [](double v) { return v < 0 || v > 1; }));
  const std::vector<float> out = local_laplacian({img, w, h}, o);
  for (float v : out) ASSERT_TRUE(v >= 0 && v <= 1) << v;
}

TEST(LocalLaplacian, BadSizesAndOptionsThrow) {
  const std::vector<float> img(3 * 64 * 64, 0.5f);
  auto flat_image = [](int w, int h) { return std::vector<float>(size_t(3 * w * h), 0.5f); };
  const std::vector<float> i65x64 = flat_image(65, 64), i64x96 = flat_image(64, 96);
  const std::vector<float> i32 = flat_image(32, 32);
  EXPECT_THROW(local_laplacian({i65x64, 65, 64}), std::invalid_argument);
  EXPECT_THROW(local_laplacian({i64x96, 64, 96}), std::invalid_argument);
  EXPECT_THROW(local_laplacian({i32, 32, 32}), std::invalid_argument);
  LocalLaplacianOptions six;
  six.pyramid_levels = 6;
  EXPECT_NO_THROW(local_laplacian({i32, 32, 32}, six));
  const std::span<const float> short_by_one = std::span<const float>(img).first(img.size() - 1);
  EXPECT_THROW(local_laplacian({short_by_one, 64, 64}), std::invalid_argument);
  EXPECT_THROW(local_laplacian({img, 64, 32}, six), std::invalid_argument);
  LocalLaplacianOptions bad;
  bad.levels = 1;
  EXPECT_THROW(local_laplacian({img, 64, 64}, bad), std::invalid_argument);
  bad = {};
  bad.epsilon = 0;
  EXPECT_THROW(local_laplacian({img, 64, 64}, bad), std::invalid_argument);
  bad = {};
  bad.pyramid_levels = 0;
  EXPECT_THROW(local_laplacian({img, 64, 64}, bad), std::invalid_argument);
  EXPECT_THROW(local_laplacian_down(std::vector<float>(15, 0.0f), 5, 3), std::invalid_argument);
  EXPECT_THROW(local_laplacian_up(std::vector<float>(5, 0.0f), 2, 3), std::invalid_argument);
}

}  // namespace
}  // namespace st
