// SPDX-License-Identifier: MIT
#include "nn/boids_net.h"

#include <gtest/gtest.h>

#include "test_util.h"

namespace st {
namespace {

BoidsNetConfig small_config(std::vector<int> residual = {}) {
  BoidsNetConfig c;
  c.input_channels = 6;
  c.first_width = 5;
  c.boids = 3;
  c.hidden = 7;
  c.residual_channels = std::move(residual);
  c.seed = 2;
  return c;
}

TEST(BoidsNet, ShapesAndParameterCount) {
  BoidsNetConfig c;  // the paper's sizes, I/O baseline width
  c.first_width = 1173;
  BoidsNet net(c);
  Tensor y = net.forward(test::random_tensor(2, 8, 1, 40, 1), false);
  EXPECT_EQ(y.n(), 2);
  EXPECT_EQ(y.c(), 160);
  const size_t expected = 8 * 1173 + (1173 * 48 + 48) + 2 * (48 * 48 + 48) + (1920 * 256 + 256) +
                          2 * (256 * 256 + 256) + (256 * 160 + 160);
  EXPECT_EQ(net.parameter_count(), expected);
  EXPECT_THROW(net.forward(Tensor(1, 8, 1, 39), false), std::invalid_argument);
}

TEST(BoidsNet, ResidualAddsTheCoarseState) {
  BoidsNet plain(small_config()), residual(small_config({2, 3, 4, 5}));
  Tensor x = test::random_tensor(2, 6, 1, 3, 3);
  Tensor a = plain.forward(x, false), b = residual.forward(x, false);
  for (int n = 0; n < 2; ++n)
    for (int boid = 0; boid < 3; ++boid)
      for (int j = 0; j < 4; ++j)
        EXPECT_FLOAT_EQ(b.data()[n * 12 + boid * 4 + j] - a.data()[n * 12 + boid * 4 + j], x.at(n, 2 + j, 0, boid));
  EXPECT_THROW(BoidsNet(small_config({1, 2})), std::invalid_argument);
}

TEST(BoidsNet, ParameterGradientsMatchFiniteDifferences) {
  BoidsNet net(small_config({2, 3, 4, 5}));
  // Identity init leaves channels exactly at 0, the leaky-ReLU kink; noise moves them off it.
  uint64_t seed = 10;
  for (Parameter* p : net.parameters()) {
    Tensor noise = test::random_like(p->value, seed++);
    for (size_t i = 0; i < p->value.size(); ++i) p->value.data()[i] += 0.1f * noise.data()[i];
  }
  Tensor x = test::random_tensor(2, 6, 1, 3, 4);
  Tensor y = net.forward(x, true);
  const Tensor r = test::random_like(y, 5);
  net.zero_grad();
  net.backward(r);
  auto loss = [&] { return test::dot(net.forward(x, false), r); };
  test::GradCheckOptions o;
  o.eps = 1e-3;
  o.atol = 1e-3;
  o.max_checks = 40;
  for (Parameter* p : net.parameters())
    test::expect_gradient(p->name, p->value.data(), p->grad.data(), p->value.size(), loss, o);
}

}  // namespace
}  // namespace st
