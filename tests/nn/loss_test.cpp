// SPDX-License-Identifier: MIT
#include "nn/loss.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "test_util.h"

namespace st {
namespace {

void check_loss_gradient(const std::function<LossResult(const Tensor&)>& fn, Tensor prediction, double eps,
                         double atol = 1e-5, bool smooth = true) {
  LossResult r = fn(prediction);
  test::GradCheckOptions o;
  o.detect_kinks = !smooth;
  o.eps = eps;
  o.atol = atol;
  test::expect_gradient("loss", prediction.data(), r.grad.data(), prediction.size(),
                        [&] { return fn(prediction).value; }, o);
}

TEST(Loss, L2AndL1Values) {
  Tensor p(1, 1, 1, 4), t(1, 1, 1, 4);
  const float pv[] = {1, 2, 3, 4}, tv[] = {0, 2, 5, 3};
  for (int i = 0; i < 4; ++i) {
    p.data()[i] = pv[i];
    t.data()[i] = tv[i];
  }
  EXPECT_DOUBLE_EQ(l2_loss(p, t).value, (1 + 0 + 4 + 1) / 4.0);
  EXPECT_DOUBLE_EQ(l1_loss(p, t).value, (1 + 0 + 2 + 1) / 4.0);
  EXPECT_FLOAT_EQ(l2_loss(p, t).grad.data()[2], 2 * (3 - 5) / 4.0f);
  EXPECT_FLOAT_EQ(l1_loss(p, t).grad.data()[2], -0.25f);
  EXPECT_THROW(l2_loss(p, Tensor(1, 1, 1, 3)), std::invalid_argument);
}

TEST(Loss, L2GradientMatchesFiniteDifferences) {
  Tensor t = test::random_tensor(2, 3, 4, 5, 1);
  check_loss_gradient([&](const Tensor& p) { return l2_loss(p, t); }, test::random_tensor(2, 3, 4, 5, 2), 1e-2);
}

TEST(Loss, L1GradientMatchesFiniteDifferences) {
  Tensor t = test::random_tensor(2, 3, 4, 5, 3);
  check_loss_gradient([&](const Tensor& p) { return l1_loss(p, t); }, test::random_tensor(2, 3, 4, 5, 4), 1e-3, 1e-5, false);
}

// Direct SSIM: for each window position, weighted moments with the 2-D Gaussian.
double naive_ssim(const Tensor& x, const Tensor& y, int k, double sigma, double range) {
  std::vector<double> g(k);
  double gs = 0;
  for (int i = 0; i < k; ++i) gs += g[i] = std::exp(-std::pow(i - (k - 1) / 2.0, 2) / (2 * sigma * sigma));
  const double c1 = std::pow(0.01 * range, 2), c2 = std::pow(0.03 * range, 2);
  double total = 0;
  int count = 0;
  for (int n = 0; n < x.n(); ++n)
    for (int c = 0; c < x.c(); ++c)
      for (int oy = 0; oy + k <= x.h(); ++oy)
        for (int ox = 0; ox + k <= x.w(); ++ox) {
          double mx = 0, my = 0, xx = 0, yy = 0, xy = 0;
          for (int i = 0; i < k; ++i)
            for (int j = 0; j < k; ++j) {
              const double w = g[i] * g[j] / (gs * gs), a = x.at(n, c, oy + i, ox + j), b = y.at(n, c, oy + i, ox + j);
              mx += w * a;
              my += w * b;
              xx += w * a * a;
              yy += w * b * b;
              xy += w * a * b;
            }
          total += (2 * mx * my + c1) * (2 * (xy - mx * my) + c2) /
                   ((mx * mx + my * my + c1) * (xx - mx * mx + yy - my * my + c2));
          ++count;
        }
  return total / count;
}

TEST(Loss, SsimMatchesDirectComputation) {
  Tensor x = test::random_tensor(2, 3, 13, 15, 5, 0, 1), y = test::random_tensor(2, 3, 13, 15, 6, 0, 1);
  for (size_t i = 0; i < y.size(); ++i) y.data()[i] = 0.5f * y.data()[i] + 0.5f * x.data()[i];
  EXPECT_NEAR(ssim(x, y), naive_ssim(x, y, 11, 1.5, 1.0), 1e-9);
  EXPECT_NEAR(ssim(x, x), 1.0, 1e-9);
  SsimOptions o;
  o.window = 7;
  o.data_range = 2;
  EXPECT_NEAR(ssim(x, y, o), naive_ssim(x, y, 7, 1.5, 2.0), 1e-9);
  EXPECT_THROW(ssim(Tensor(1, 1, 8, 20), Tensor(1, 1, 8, 20)), std::invalid_argument);
}

TEST(Loss, SsimGradientMatchesFiniteDifferences) {
  Tensor t = test::random_tensor(1, 2, 13, 12, 7, 0, 1);
  check_loss_gradient([&](const Tensor& p) { return ssim_loss(p, t); }, test::random_tensor(1, 2, 13, 12, 8, 0, 1),
                      1e-3, 1e-6);
}

TEST(Loss, BasicLossAddsWeightedPerceptualTerm) {
  Tensor p = test::random_tensor(1, 3, 12, 12, 9, 0, 1), t = test::random_tensor(1, 3, 12, 12, 10, 0, 1);
  auto perceptual = make_perceptual_loss("ssim");
  LossResult r = basic_loss(p, t, perceptual.get(), 0.04);
  EXPECT_NEAR(r.value, l2_loss(p, t).value + 0.04 * ssim_loss(p, t).value, 1e-12);
  EXPECT_NEAR(r.grad.data()[17], l2_loss(p, t).grad.data()[17] + 0.04f * ssim_loss(p, t).grad.data()[17], 1e-7);
  EXPECT_THROW(make_perceptual_loss("lpips"), std::invalid_argument);
}

TEST(Loss, BceWithLogitsValuesAndGradient) {
  Tensor z(1, 1, 1, 3);
  z.data()[0] = 0;
  z.data()[1] = 50;
  z.data()[2] = -2;
  // mean(log 2, 0 (label 1, z = 50), log(1 + e^2))
  EXPECT_NEAR(bce_with_logits(z, 1).value, (std::log(2.0) + 0 + std::log1p(std::exp(2.0))) / 3, 1e-7);
  EXPECT_NEAR(bce_with_logits(z, 0).value, (std::log(2.0) + 50 + std::log1p(std::exp(-2.0))) / 3, 1e-6);
  for (float label : {0.0f, 1.0f})
    check_loss_gradient([&](const Tensor& p) { return bce_with_logits(p, label); },
                        test::random_tensor(2, 1, 3, 4, 11, -3, 3), 1e-3, 1e-6);
}

}  // namespace
}  // namespace st
