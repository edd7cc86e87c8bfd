// Defocus blur (the paper §5.3 post-processing target): each stage against a slow direct
// implementation of its formula written here, and the properties the pipeline relies on.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>
#include <vector>

#include "apps/lib/image/defocus_blur.h"
#include "tests/apps/test_noise.h"

namespace st {
namespace {

using testing_images::noise;

// Reflect-101 by repeated folding, written independently of the library's modular form.
int fold(int i, int n) {
  if (n == 1) return 0;
  while (i < 0 || i >= n) {
    if (i < 0) i = -i;
    if (i >= n) i = 2 * (n - 1) - i;
  }
  return i;
}

// The 2-D blur by the outer product of `taps` with itself, directly (not separably), in double.
std::vector<double> direct_separable(const std::vector<float>& img, int w, int h, const std::vector<double>& taps) {
  const int r = int(taps.size()) / 2;
  std::vector<double> out(img.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double sum = 0;
      for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx)
          sum += taps[size_t(dy + r)] * taps[size_t(dx + r)] * img[size_t(fold(y + dy, h) * w + fold(x + dx, w))];
      out[size_t(y * w + x)] = sum;
    }
  return out;
}

// The 2-D Gaussian in double: weight exp(-(dx^2 + dy^2) / (2 s^2)) / sum, the outer product of
// the normalised 1-D taps.
std::vector<double> direct_gaussian(const std::vector<float>& img, int w, int h, int ksize, double sigma) {
  const int r = ksize / 2;
  std::vector<double> taps;
  double total = 0;
  for (int d = -r; d <= r; ++d) total += taps.emplace_back(std::exp(-d * d / (2 * sigma * sigma)));
  for (double& t : taps) t /= total;
  return direct_separable(img, w, h, taps);
}

// OpenCV's fixed kernels for sizes 3 and 5 (GaussianBlur with sigma 0).
const std::vector<double> kTable3 = {0.25, 0.5, 0.25}, kTable5 = {1 / 16.0, 4 / 16.0, 6 / 16.0, 4 / 16.0, 1 / 16.0};

// The bilateral filter's plain formula in double with std::exp.
std::vector<double> direct_bilateral(const std::vector<float>& img, int w, int h, double sc,
                                     double ss, int radius) {
  std::vector<double> out(img.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double c = img[size_t(y * w + x)];
      double num = 0, den = 0;
      for (int dy = -radius; dy <= radius; ++dy)
        for (int dx = -radius; dx <= radius; ++dx) {
          if (dx * dx + dy * dy > radius * radius) continue;
          const double v = img[size_t(fold(y + dy, h) * w + fold(x + dx, w))];
          const double wt = std::exp(-(dx * dx + dy * dy) / (2 * ss * ss)) *
                            std::exp(-(v - c) * (v - c) / (2 * sc * sc));
          num += wt * v;
          den += wt;
        }
      out[size_t(y * w + x)] = num / den;
    }
  return out;
}

// The whole sigma map from its definition, on direct_bilateral.
std::vector<double> direct_sigma_map(const std::vector<float>& ray_t, int w, int h) {
  float far = -1;
  for (float t : ray_t)
    if (std::isfinite(t) && t > 0) far = std::max(far, t);
  std::vector<float> depth(ray_t);
  for (float& t : depth)
    if (!(std::isfinite(t) && t > 0)) t = far;
  const std::vector<double> s = direct_bilateral(depth, w, h, 15, 15, 22);
  const auto [lo_it, hi_it] = std::minmax_element(s.begin(), s.end());
  const double lo = *lo_it, hi = *hi_it;
  std::vector<double> sigma(s.size());
  for (size_t i = 0; i < s.size(); ++i)
    sigma[i] = 5.3 * std::max(1.2 * (s[i] - lo) / (hi - lo) - 0.2, 0.0);
  return sigma;
}

double max_abs_diff(const std::vector<float>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double m = 0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

TEST(DefocusBlur, StackSigmasFollowOpenCvRule) {
  const std::array<double, 6> s = defocus_stack_sigmas();
  const double expected[6] = {0, 0.8, 1.1, 1.7, 2.9, 5.3};
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(s[size_t(i)], expected[i], 1e-12) << i;
}

TEST(DefocusBlur, KernelIsANormalisedSampledGaussian) {
  for (int ksize : kDefocusKernelSizes) {
    const double sigma = opencv_gaussian_sigma(ksize);
    const std::vector<float> k = gaussian_kernel(ksize, sigma);
    ASSERT_EQ(k.size(), size_t(ksize));
    double sum = 0;
    for (float v : k) sum += v;
    EXPECT_NEAR(sum, 1.0, 1e-6) << ksize;
    const int r = ksize / 2;
    for (int i = 0; i < ksize; ++i)
      EXPECT_NEAR(k[size_t(i)] / k[size_t(r)], std::exp(-(i - r) * (i - r) / (2 * sigma * sigma)),
                  1e-6)
          << ksize << " tap " << i;
  }
}

TEST(DefocusBlur, TheStackUsesOpenCvsFixedKernelsUpToSize7) {
  for (int ksize : {3, 5, 7}) {
    const std::vector<float> k = opencv_default_kernel(ksize);
    ASSERT_EQ(k.size(), size_t(ksize));
    double sum = 0;
    for (float v : k) sum += v;
    EXPECT_EQ(sum, 1.0) << ksize;
    EXPECT_NE(k, gaussian_kernel(ksize, opencv_gaussian_sigma(ksize))) << ksize;
  }
  EXPECT_EQ(opencv_default_kernel(3), (std::vector<float>{0.25f, 0.5f, 0.25f}));
  EXPECT_EQ(opencv_default_kernel(9), gaussian_kernel(9, opencv_gaussian_sigma(9)));
  EXPECT_THROW(separable_blur(std::vector<float>(4, 1.0f), 2, 2, {0.5f, 0.5f}), std::invalid_argument);
}

TEST(DefocusBlur, GaussianMatchesDirect2dReflect101) {
  const int w = 37, h = 23;
  const std::vector<float> img = noise(size_t(w * h), 1);
  for (int ksize : kDefocusKernelSizes) {
    const double sigma = opencv_gaussian_sigma(ksize);
    EXPECT_LT(max_abs_diff(gaussian_blur(img, w, h, ksize, sigma),
                           direct_gaussian(img, w, h, ksize, sigma)),
              2e-6)
        << ksize;
  }
  // A kernel much wider than the image reflects more than once.
  const std::vector<float> tiny = noise(7 * 5, 2);
  EXPECT_LT(max_abs_diff(gaussian_blur(tiny, 7, 5, 33, 5.3), direct_gaussian(tiny, 7, 5, 33, 5.3)),
            2e-6);
  const std::vector<float> column = noise(6, 3);
  EXPECT_LT(max_abs_diff(gaussian_blur(column, 1, 6, 17, 2.9),
                         direct_gaussian(column, 1, 6, 17, 2.9)),
            2e-6);
}

TEST(DefocusBlur, GaussianOfConstantIsConstant) {
  const std::vector<float> img(size_t(19 * 11), 0.37f);
  for (int ksize : kDefocusKernelSizes)
    for (float v : gaussian_blur(img, 19, 11, ksize, opencv_gaussian_sigma(ksize)))
      ASSERT_NEAR(v, 0.37f, 1e-6) << ksize;
}

TEST(DefocusBlur, DeltaGivesTheKernel) {
  const int n = 41, c = 20, ksize = 17;
  std::vector<float> img(size_t(n * n), 0.0f);
  img[size_t(c * n + c)] = 1;
  const std::vector<float> k = gaussian_kernel(ksize, 2.9);
  const std::vector<float> out = gaussian_blur(img, n, n, ksize, 2.9);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const int i = x - c + ksize / 2, j = y - c + ksize / 2;
      const bool inside = i >= 0 && i < ksize && j >= 0 && j < ksize;
      const double expected = inside ? double(k[size_t(i)]) * k[size_t(j)] : 0.0;
      ASSERT_NEAR(out[size_t(y * n + x)], expected, 1e-8) << x << "," << y;
    }
}

TEST(DefocusBlur, Reflect101OnATinyImage) {
  // Row 1 2 4 padded for a 5-tap kernel reads 4 2 | 1 2 4 | 2 1 (the edge is not repeated).
  const std::vector<float> row = {1, 2, 4};
  const double s = 1.1, e1 = std::exp(-1 / (2 * s * s)), e2 = std::exp(-4 / (2 * s * s));
  const double sum = 1 + 2 * e1 + 2 * e2, k0 = 1 / sum, k1 = e1 / sum, k2 = e2 / sum;
  const std::vector<float> out = gaussian_blur(row, 3, 1, 5, s);
  EXPECT_NEAR(out[0], k2 * 4 + k1 * 2 + k0 * 1 + k1 * 2 + k2 * 4, 1e-6);
  EXPECT_NEAR(out[1], k2 * 2 + k1 * 1 + k0 * 2 + k1 * 4 + k2 * 2, 1e-6);
  EXPECT_NEAR(out[2], k2 * 1 + k1 * 2 + k0 * 4 + k1 * 2 + k2 * 1, 1e-6);
  // The same row as a column, and a 1x1 image, which reflects onto itself.
  const std::vector<float> col = gaussian_blur(row, 1, 3, 5, s);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(col[size_t(i)], out[size_t(i)], 1e-6);
  EXPECT_NEAR(gaussian_blur(std::vector<float>{0.25f}, 1, 1, 33, 5.3)[0], 0.25f, 1e-6);
  // 33 taps on 3 pixels: the padded row repeats with period 4 (1 2 4 2 1 2 4 2 ...).
  const std::vector<float> k = gaussian_kernel(33, 5.3);
  const float pattern[4] = {1, 2, 4, 2};
  const std::vector<float> wide = gaussian_blur(row, 3, 1, 33, 5.3);
  for (int x = 0; x < 3; ++x) {
    double expected = 0;
    for (int i = -16; i <= 16; ++i) expected += k[size_t(i + 16)] * pattern[((x + i) % 4 + 4) % 4];
    EXPECT_NEAR(wide[size_t(x)], expected, 1e-6) << x;
  }
}

TEST(DefocusBlur, BilateralRadiusRoundsHalvesToEvenLikeCvRound) {
  EXPECT_EQ(bilateral_radius(15), 22);  // 22.5
  EXPECT_EQ(bilateral_radius(5), 8);    // 7.5
  EXPECT_EQ(bilateral_radius(7), 10);   // 10.5
  EXPECT_EQ(bilateral_radius(2), 3);
  EXPECT_EQ(bilateral_radius(0.2), 1);  // at least 1
}

TEST(DefocusBlur, BilateralMatchesThePlainFormula) {
  // Depth-like: a step between two noisy ramps, within and beyond sigma_colour of each other.
  const int w = 53, h = 41;
  std::vector<float> depth = noise(size_t(w * h), 4);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float& t = depth[size_t(y * w + x)];
      t = 10 + 0.5f * float(x) + 4 * t + (x + y > 50 ? 40.0f : 0.0f);
    }
  const std::vector<float> fast = bilateral_filter(depth, w, h, 15, 15);
  // Float sums of ~1600 weighted taps against double: a few 1e-6 of the values' spread.
  EXPECT_LT(max_abs_diff(fast, direct_bilateral(depth, w, h, 15, 15, 22)), 5e-5);
  const std::vector<float> other = bilateral_filter(depth, w, h, 4, 3);
  EXPECT_LT(max_abs_diff(other, direct_bilateral(depth, w, h, 4, 3, 4)), 5e-5);
  // A window far wider than the image.
  const std::vector<float> tiny = {1, 5, 2, 30, 4, 8, 3, 9, 7, 6, 2, 40, 1, 3, 5};
  EXPECT_LT(max_abs_diff(bilateral_filter(tiny, 5, 3, 15, 15),
                         direct_bilateral(tiny, 5, 3, 15, 15, 22)),
            5e-5);
  const std::vector<float> line = {3, 9, 27};
  EXPECT_LT(max_abs_diff(bilateral_filter(line, 1, 3, 15, 15),
                         direct_bilateral(line, 1, 3, 15, 15, 22)),
            5e-5);
}

TEST(DefocusBlur, DepthRampIsSharpNearAndMostBlurredFar) {
  const int w = 200, h = 8;
  std::vector<float> t(size_t(w * h));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) t[size_t(y * w + x)] = 1.0f + float(x);
  const std::vector<float> sigma = defocus_sigma_map(t, w, h);
  EXPECT_LT(max_abs_diff(sigma, direct_sigma_map(t, w, h)), 2e-5);
  const float top = *std::max_element(sigma.begin(), sigma.end());
  EXPECT_EQ(top, float(defocus_stack_sigmas().back()));
  for (int y = 0; y < h; ++y) {
    // Well inside the d <= 1/6 part (border smoothing shifts the normalised depth a little).
    for (int x = 0; x < 30; ++x) ASSERT_EQ(sigma[size_t(y * w + x)], 0.0f) << x << "," << y;
    EXPECT_EQ(sigma[size_t(y * w + w - 1)], top) << y;
    for (int x = 1; x < w; ++x) ASSERT_GE(sigma[size_t(y * w + x)], sigma[size_t(y * w + x - 1)]);
  }
}

TEST(DefocusBlur, MissesTakeTheFarthestHit) {
  const int w = 31, h = 17;
  std::vector<float> t = noise(size_t(w * h), 5);
  for (float& v : t) v = 2 + 50 * v;
  std::vector<float> with_misses = t;
  const float miss[4] = {0.0f, -3.0f, std::numeric_limits<float>::infinity(),
                         std::numeric_limits<float>::quiet_NaN()};
  for (size_t i = 0; i < t.size(); i += 7) with_misses[i] = miss[(i / 7) % 4];
  float top = 0;
  for (size_t i = 0; i < t.size(); ++i)
    if (i % 7 != 0) top = std::max(top, t[i]);
  std::vector<float> replaced = with_misses;
  for (size_t i = 0; i < t.size(); i += 7) replaced[i] = top;
  EXPECT_EQ(defocus_sigma_map(with_misses, w, h), defocus_sigma_map(replaced, w, h));
}

TEST(DefocusBlur, AllMissesOrConstantDepthLeaveTheImageUnchanged) {
  const int w = 23, h = 13;
  const std::vector<float> img = noise(size_t(3 * w * h), 6);
  const std::vector<float> all_miss(size_t(w * h), 0.0f), constant(size_t(w * h), 7.5f);
  for (const auto* t : {&all_miss, &constant}) {
    const std::vector<float> sigma = defocus_sigma_map(*t, w, h);
    EXPECT_TRUE(std::all_of(sigma.begin(), sigma.end(), [](float s) { return s == 0; }));
    EXPECT_EQ(defocus_blur_from_ray_t({img, w, h}, *t), img);
  }
}

TEST(DefocusBlur, TentHitsTheStackLevelsAtTheirSigmas) {
  const int w = 30, h = 20;
  const size_t n = size_t(w * h);
  const std::vector<float> img = noise(3 * n, 7);
  const std::array<double, 6> sig = defocus_stack_sigmas();
  std::vector<std::vector<float>> stack(6);  // stack[l]: 3 planes
  stack[0] = img;
  for (size_t l = 1; l < 6; ++l)
    for (size_t c = 0; c < 3; ++c) {
      const std::vector<float> b = separable_blur(std::span<const float>(img).subspan(c * n, n), w, h,
                                                  opencv_default_kernel(kDefocusKernelSizes[l - 1]));
      stack[l].insert(stack[l].end(), b.begin(), b.end());
    }
  // Pixel i: level i % 6 exactly, or past the last level, or halfway between levels 1 and 2.
  std::vector<float> sigma(n);
  for (size_t i = 0; i < n; ++i)
    sigma[i] = i % 8 < 6 ? float(sig[i % 8]) : i % 8 == 6 ? 9.0f : float((sig[1] + sig[2]) / 2);
  const std::vector<float> out = defocus_blur({img, w, h}, sigma);
  for (size_t i = 0; i < n; ++i)
    for (size_t c = 0; c < 3; ++c) {
      const size_t p = c * n + i;
      if (i % 8 < 6) ASSERT_EQ(out[p], stack[i % 8][p]) << i;
      else if (i % 8 == 6) ASSERT_EQ(out[p], stack[5][p]) << i;
      else ASSERT_NEAR(out[p], 0.5 * (stack[1][p] + stack[2][p]), 1e-6) << i;
    }
}

TEST(DefocusBlur, PipelineMatchesItsDefinition) {
  const int w = 40, h = 28;
  const size_t n = size_t(w * h);
  const std::vector<float> img = noise(3 * n, 8);
  std::vector<float> t(n);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      t[size_t(y * w + x)] = x < 25 ? 3.0f + 0.1f * float(y) : 40.0f - float(x) * 0.5f;
  t[5] = 0;  // a miss
  const std::vector<double> sigma = direct_sigma_map(t, w, h);
  const double levels[6] = {0, 0.8, 1.1, 1.7, 2.9, 5.3};
  const int ksizes[6] = {1, 3, 5, 9, 17, 33};
  std::vector<std::vector<double>> stack(6);
  for (int l = 0; l < 6; ++l)
    for (size_t c = 0; c < 3; ++c) {
      const std::vector<float> plane(img.begin() + std::ptrdiff_t(c * n),
                                     img.begin() + std::ptrdiff_t((c + 1) * n));
      const std::vector<double> b = l == 0   ? std::vector<double>(plane.begin(), plane.end())
                                    : l <= 2 ? direct_separable(plane, w, h, l == 1 ? kTable3 : kTable5)
                                             : direct_gaussian(plane, w, h, ksizes[l], levels[l]);
      stack[size_t(l)].insert(stack[size_t(l)].end(), b.begin(), b.end());
    }
  std::vector<double> expected(3 * n);
  for (size_t i = 0; i < n; ++i) {
    int l = 0;
    while (l < 5 && levels[l + 1] <= sigma[i]) ++l;
    const double u = l == 5 ? 0 : (sigma[i] - levels[l]) / (levels[l + 1] - levels[l]);
    for (size_t c = 0; c < 3; ++c)
      expected[c * n + i] = (1 - u) * stack[size_t(l)][c * n + i] +
                            (l == 5 ? 0 : u * stack[size_t(l + 1)][c * n + i]);
  }
  EXPECT_LT(max_abs_diff(defocus_blur_from_ray_t({img, w, h}, t), expected), 2e-5);
}

TEST(DefocusBlur, BadInputThrows) {
  const std::vector<float> plane(12, 1.0f), rgb(36, 0.5f);
  EXPECT_THROW(gaussian_blur(plane, 4, 4, 3, 0.8), std::invalid_argument);
  EXPECT_THROW(gaussian_blur(plane, 4, 3, 4, 0.8), std::invalid_argument);
  EXPECT_THROW(gaussian_blur(plane, 4, 3, 3, 0.0), std::invalid_argument);
  EXPECT_THROW(gaussian_blur(plane, 0, 3, 3, 0.8), std::invalid_argument);
  EXPECT_THROW(bilateral_filter(plane, 3, 3, 15, 15), std::invalid_argument);
  EXPECT_THROW(bilateral_filter(plane, 4, 3, -1, 15), std::invalid_argument);
  std::vector<float> with_nan = plane;
  with_nan[3] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(bilateral_filter(with_nan, 4, 3, 15, 15), std::invalid_argument);
  EXPECT_THROW(defocus_sigma_map(plane, 4, 4), std::invalid_argument);
  EXPECT_THROW(defocus_blur({rgb, 4, 4}, plane), std::invalid_argument);
  EXPECT_THROW(defocus_blur({rgb, 4, 3}, std::vector<float>(11, 0.0f)), std::invalid_argument);
  EXPECT_THROW(defocus_blur({rgb, 4, 3}, std::vector<float>(12, -1.0f)), std::invalid_argument);
  EXPECT_THROW(defocus_blur_from_ray_t({rgb, 4, 3}, std::vector<float>(13, 1.0f)),
               std::invalid_argument);
  EXPECT_NO_THROW(defocus_blur({rgb, 4, 3}, plane));
}

}  // namespace
}  // namespace st
