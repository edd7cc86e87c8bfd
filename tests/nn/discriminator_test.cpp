// SPDX-License-Identifier: MIT
#include "nn/discriminator.h"

#include <gtest/gtest.h>

#include <cmath>

#include "nn/loss.h"
#include "test_util.h"

namespace st {
namespace {

TEST(PatchGan, OutputShapeAndReceptiveFieldOf34) {
  PatchGanConfig c;
  c.base_width = 4;
  PatchGanDiscriminator d(c);
  Tensor x = test::random_tensor(2, 6, 70, 66, 1);
  Tensor y = d.forward(x, true);
  EXPECT_EQ(y.c(), 1);
  EXPECT_EQ(y.h(), 10);  // 70 -> 34 -> 16 -> 13 -> 10
  EXPECT_EQ(y.w(), 9);
  // In inference mode (fixed statistics) logit (0, 0) depends on exactly the top-left 34 x 34.
  Tensor small = test::random_tensor(1, 6, 40, 40, 2);
  Tensor base = d.forward(small, false);
  int max_y = -1, max_x = -1;
  for (int yy = 0; yy < 40; yy += 3)
    for (int xx = 0; xx < 40; xx += 3) {
      Tensor p = small;
      p.at(0, 0, yy, xx) += 5.0f;
      Tensor out = d.forward(p, false);
      if (out.at(0, 0, 0, 0) != base.at(0, 0, 0, 0)) {
        max_y = std::max(max_y, yy);
        max_x = std::max(max_x, xx);
      }
    }
  EXPECT_EQ(max_y, 33);
  EXPECT_EQ(max_x, 33);
  Tensor p = small;
  p.at(0, 0, 34, 34) += 5.0f;
  EXPECT_EQ(d.forward(p, false).at(0, 0, 0, 0), base.at(0, 0, 0, 0));
}

TEST(PatchGan, GradientsMatchFiniteDifferences) {
  PatchGanConfig c;
  c.input_channels = 3;
  c.base_width = 2;
  PatchGanDiscriminator d(c);
  Tensor x = test::random_tensor(2, 3, 36, 35, 3);
  Tensor y = d.forward(x, true);
  const Tensor r = test::random_like(y, 4);
  d.zero_grad();
  Tensor gx = d.backward(r);
  auto loss = [&] { return test::dot(d.forward(x, true), r); };
  test::GradCheckOptions o;
  o.eps = 1e-3;
  o.atol = 2e-3;
  o.max_checks = 40;
  test::expect_gradient("input", x.data(), gx.data(), x.size(), loss, o);
  for (Parameter* p : d.parameters())
    test::expect_gradient(p->name, p->value.data(), p->grad.data(), p->value.size(), loss, o);
}

TEST(PatchGan, DiscriminatorLossesOfAppendixD) {
  PatchGanConfig c;
  c.base_width = 2;
  PatchGanDiscriminator d(c);
  Tensor logits = d.forward(test::random_tensor(1, 6, 34, 34, 5), true);
  // L_D = CE(D(real), 1) + CE(D(fake), 0); generator term CE(D(fake), 1): for logit z,
  // CE(z,1) = log(1 + e^-z).
  const double z = logits.data()[0];
  EXPECT_NEAR(bce_with_logits(logits, 1).value, std::log1p(std::exp(-z)), 1e-6);
  EXPECT_NEAR(bce_with_logits(logits, 0).value, std::log1p(std::exp(z)), 1e-6);
}

}  // namespace
}  // namespace st
