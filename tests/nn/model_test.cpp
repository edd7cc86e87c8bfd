// SPDX-License-Identifier: MIT
#include "nn/model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>

#include "nn/adam.h"
#include "nn/concat.h"
#include "nn/loss.h"
#include "nn/parallel.h"
#include "test_util.h"

namespace st {
namespace {

DenoiseNetConfig tiny(Padding padding, InitScheme init = InitScheme::Xavier) {
  DenoiseNetConfig c;
  c.input_channels = 5;
  c.first_width = 4;
  c.width = 3;
  c.padding = padding;
  c.init = init;
  c.seed = 3;
  return c;
}

TEST(DenoiseNet, ParameterCountEqualsClosedForm) {
  for (int n : {200, 23, 7}) {
    DenoiseNetConfig c;
    c.input_channels = n;
    DenoiseNet net(c);
    // N*K + (K*48 + 48) + 2*(48*48 + 48) + 5*(9*48*48 + 48) + 3*(48*48 + 48) + (48*3 + 3)
    const size_t closed = size_t(n) * 48 + (48 * 48 + 48) + 2 * (48 * 48 + 48) + 5 * (9 * 48 * 48 + 48) +
                          3 * (48 * 48 + 48) + (48 * 3 + 3);
    EXPECT_EQ(net.parameter_count(), closed);
    EXPECT_EQ(DenoiseNet::parameter_count_for(c), closed);
  }
  DenoiseNetConfig rgbx;
  rgbx.input_channels = 4;
  rgbx.first_width = 389;
  DenoiseNet net(rgbx);
  EXPECT_EQ(net.parameter_count(), DenoiseNet::parameter_count_for(rgbx));
  EXPECT_EQ(net.layers().size(), 13u);
}

TEST(DenoiseNet, BaselineWidthRuleReproducesTheReferenceWidths) {
  // K = round(48 (N + 49) / (M + 49)); Venice N = 706 with M = 7 gives the reference's 647?
  // The reference's hard-coded widths follow from its trace lengths; check the rule itself.
  EXPECT_EQ(width_for_baseline(200, 4), int(std::lround(48.0 * 249 / 53)));
  EXPECT_EQ(width_for_baseline(200, 4), 226);  // Mandelbrot simplified, M = 4
  EXPECT_EQ(width_for_baseline(11, 11), 48);   // full trace as long as the RGBx set: same width
  EXPECT_THROW(width_for_baseline(0, 4), std::invalid_argument);
}

TEST(DenoiseNet, ValidPaddingConsumesTheSixteenPixelMargin) {
  DenoiseNet net(tiny(Padding::Valid));
  Tensor y = net.infer(test::random_tensor(2, 5, 40, 35, 1));
  EXPECT_EQ(y.n(), 2);
  EXPECT_EQ(y.c(), 3);
  EXPECT_EQ(y.h(), 8);
  EXPECT_EQ(y.w(), 3);
  EXPECT_EQ(net.output_size(352), 320);
  DenoiseNet same(tiny(Padding::Same));
  Tensor z = same.infer(test::random_tensor(1, 5, 10, 7, 1));
  EXPECT_EQ(z.h(), 10);
  EXPECT_EQ(z.w(), 7);
  EXPECT_THROW(net.infer(Tensor(1, 5, 30, 40)), std::invalid_argument);
}

TEST(DenoiseNet, IdentityInitPassesTheColourThroughLayersTwoToTwelve) {
  // With identity init, layers 1-12 carry the colour to channels 0..2 (through leaky ReLU), so a
  // non-negative colour reaches layer 13's input unchanged.
  DenoiseNetConfig c = tiny(Padding::Valid, InitScheme::Identity);
  c.width = 48;
  c.first_width = 48;
  c.colour_inputs = {2, 3, 4};
  DenoiseNet net(c);
  Tensor x = test::random_tensor(1, 5, 34, 35, 2, 0, 1);
  Sequential& layers = net.layers();
  Tensor h = x;
  for (size_t i = 0; i + 1 < layers.size(); ++i) h = layers.layer(i).forward(h, false);
  for (int ch = 0; ch < 3; ++ch)
    for (int r = 0; r < 2; ++r)
      for (int q = 0; q < 3; ++q) EXPECT_FLOAT_EQ(h.at(0, ch, r, q), x.at(0, 2 + ch, r + 16, q + 16));
  for (int r = 0; r < 2; ++r) EXPECT_EQ(h.at(0, 5, r, 0), 0.0f);
  c.colour_inputs = {0, 1, 7};
  EXPECT_THROW(DenoiseNet{c}, std::invalid_argument);
}

// near_identity: the reference init plus small noise, with positive inputs, so pre-activations
// stay well away from the leaky-ReLU kink (>= 0.2 here) and every finite difference is exact.
// The Xavier case exercises the negative branch end to end; kinks there are checked against the
// one-sided slopes (test_util.h).
void check_model_gradients(Padding padding, int h, int w, bool near_identity) {
  DenoiseNet net(tiny(padding, near_identity ? InitScheme::Identity : InitScheme::Xavier));
  uint64_t seed = 5;
  for (Parameter* p : net.parameters()) {
    if (near_identity) {
      Tensor noise = test::random_like(p->value, seed++);
      for (size_t i = 0; i < p->value.size(); ++i) p->value.data()[i] += 0.01f * noise.data()[i];
    } else if (p->name.find("bias") != std::string::npos) {
      test::randomize(p->value, seed++, 0.2f);
    }
  }
  Tensor x = near_identity ? test::random_tensor(1, 5, h, w, 6, 0.3f, 1.0f) : test::random_tensor(1, 5, h, w, 6);
  Tensor y = net.forward(x);
  const Tensor r = test::random_like(y, 7);
  net.zero_grad();
  Tensor gx = net.backward(r, true);
  ASSERT_TRUE(gx.same_shape(x));
  auto loss = [&] { return test::dot(net.infer(x), r); };
  // The loss is piecewise linear in every value; away from kinks a large step is exact and
  // keeps float rounding of the forward (~1e-6 of the loss) negligible.
  test::GradCheckOptions o;
  o.eps = near_identity ? 1e-2 : 1e-3;
  o.atol = 1e-3;
  o.max_checks = 40;
  if (near_identity) o.max_skip_fraction = 0;
  test::expect_gradient("input", x.data(), gx.data(), x.size(), loss, o);
  for (Parameter* p : net.parameters())
    test::expect_gradient(p->name, p->value.data(), p->grad.data(), p->value.size(), loss, o);
}

TEST(DenoiseNet, EndToEndGradientsMatchFiniteDifferencesValid) { check_model_gradients(Padding::Valid, 35, 37, true); }
TEST(DenoiseNet, EndToEndGradientsMatchFiniteDifferencesSame) { check_model_gradients(Padding::Same, 9, 11, true); }
TEST(DenoiseNet, EndToEndGradientsMatchFiniteDifferencesXavier) { check_model_gradients(Padding::Same, 7, 8, false); }

TEST(DenoiseNet, OverfitsOneExample) {
  DenoiseNetConfig c;
  c.input_channels = 8;
  c.first_width = 16;
  c.width = 16;
  c.padding = Padding::Same;
  DenoiseNet net(c);
  Tensor x = test::random_tensor(1, 8, 32, 32, 8, 0, 1);
  Tensor target(1, 3, 32, 32);
  for (int ch = 0; ch < 3; ++ch)
    for (int i = 0; i < 32 * 32; ++i)  // a non-linear function of channels the init ignores
      target.plane(0, ch)[i] =
          std::max(0.0f, x.plane(0, ch)[i] + 0.5f * x.plane(0, 3 + ch)[i] - 0.6f) + 0.2f * x.plane(0, 7)[i];
  AdamOptions o;
  o.learning_rate = 2e-3;
  Adam adam(net.parameters(), o);
  double first = 0, last = 0;
  for (int step = 0; step < 400; ++step) {
    LossResult loss = l2_loss(net.forward(x), target);
    if (step == 0) first = loss.value;
    last = loss.value;
    adam.zero_grad();
    net.backward(loss.grad);
    adam.step();
  }
  // 400 steps bring the loss well below both bounds, and it keeps falling with more.
  EXPECT_LT(last, 5e-4);
  EXPECT_LT(last, first / 500);
}

TEST(DenoiseNet, OneAndTwoThreadsGiveIdenticalResults) {
  DenoiseNetConfig c;
  c.input_channels = 10;
  c.init = InitScheme::Xavier;
  c.padding = Padding::Valid;
  Tensor x = test::random_tensor(2, 10, 80, 70, 9);
  auto run = [&](int threads, Tensor& y, std::vector<float>& grads) {
    set_nn_threads(threads);
    DenoiseNet net(c);
    y = net.forward(x);
    net.zero_grad();
    net.backward(test::random_like(y, 10));
    for (Parameter* p : net.parameters()) grads.insert(grads.end(), p->grad.data(), p->grad.data() + p->grad.size());
  };
  Tensor y1, y2;
  std::vector<float> g1, g2;
  run(1, y1, g1);
  run(2, y2, g2);
  set_nn_threads(0);
  ASSERT_TRUE(y1.same_shape(y2));
  EXPECT_EQ(0, std::memcmp(y1.data(), y2.data(), y1.size() * 4));
  ASSERT_EQ(g1.size(), g2.size());
  EXPECT_EQ(0, std::memcmp(g1.data(), g2.data(), g1.size() * 4));
}

TEST(DenoiseNet, FusedInferenceEqualsLayerByLayerForward) {
  for (int channels : {13, 80})  // 80: layer 1 takes the kernel's gather path (Cin > 64)
    for (Padding padding : {Padding::Valid, Padding::Same}) {
      DenoiseNetConfig c;
      c.input_channels = channels;
      c.colour_inputs = {0, 1, 2};
      c.init = InitScheme::Xavier;
      c.padding = padding;
      DenoiseNet net(c);
      Tensor x = test::random_tensor(2, channels, 45, 61, 11);  // pixel runs with ragged ends
      Tensor a = net.forward(x), b = net.infer(x);
      ASSERT_TRUE(a.same_shape(b));
      EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * 4)) << padding_name(padding) << " N=" << channels;
    }
}

TEST(DenoiseNet, FusedTrainingStepEqualsLayerByLayer) {
  // forward() and backward() run the 1x1 layers fused per pixel run; the output, the input
  // gradient and every parameter gradient equal the plain Sequential path's bit for bit.
  DenoiseNetConfig c;
  c.input_channels = 7;
  c.init = InitScheme::Xavier;
  c.padding = Padding::Same;
  DenoiseNet net(c);
  Tensor x = test::random_tensor(2, 7, 50, 45, 12);  // 2250 pixels: ragged last runs and tasks
  auto step = [&](bool fused, Tensor& y, Tensor& gx, std::vector<Tensor>& grads) {
    net.zero_grad();
    y = fused ? net.forward(x) : net.layers().forward(x, true);
    const Tensor g = test::random_like(y, 13);
    gx = fused ? net.backward(g, true) : net.layers().backward(g, true);
    grads.clear();
    for (Parameter* p : net.parameters()) grads.push_back(p->grad);
  };
  Tensor y1, gx1, y2, gx2;
  std::vector<Tensor> g1, g2;
  step(true, y1, gx1, g1);
  step(false, y2, gx2, g2);
  ASSERT_TRUE(y1.same_shape(y2));
  EXPECT_EQ(0, std::memcmp(y1.data(), y2.data(), y1.size() * 4));
  EXPECT_EQ(0, std::memcmp(gx1.data(), gx2.data(), gx1.size() * 4));
  ASSERT_EQ(g1.size(), g2.size());
  for (size_t i = 0; i < g1.size(); ++i) EXPECT_EQ(0, std::memcmp(g1[i].data(), g2[i].data(), g1[i].size() * 4)) << i;
}

// The temporal generator (paper Appendix F): late planes join layer 1's output.
DenoiseNetConfig tiny_with_late(Padding padding) {
  DenoiseNetConfig c = tiny(padding);
  c.late_channels = 2;
  return c;
}

TEST(DenoiseNet, LatePlanesJoinLayerOnesOutputBeforeLayerTwo) {
  DenoiseNet net(tiny_with_late(Padding::Valid));
  EXPECT_EQ(net.parameter_count(), DenoiseNet::parameter_count_for(net.config()));
  EXPECT_EQ(net.parameter_count(), DenoiseNet::parameter_count_for(tiny(Padding::Valid)) + 2 * 3);
  const Tensor x = test::random_tensor(2, 5, 40, 35, 1), late = test::random_tensor(2, 2, 40, 35, 2);
  // Layer by layer: layer 1, the join, then layers 2-13.
  Sequential& layers = net.layers();
  const Tensor reduced = layers.layer(0).forward(x, false);
  Tensor h = concat_channels({&reduced, &late});
  for (size_t i = 1; i < layers.size(); ++i) h = layers.layer(i).forward(h, false);
  const Tensor fused = net.infer(x, &late), trained = net.forward(x, &late);
  ASSERT_TRUE(h.same_shape(fused));
  EXPECT_EQ(0, std::memcmp(h.data(), fused.data(), h.size() * 4));
  EXPECT_EQ(0, std::memcmp(h.data(), trained.data(), h.size() * 4));
  // The late planes matter.
  Tensor other = late;
  other.data()[0] += 1.0f;
  const Tensor changed = net.infer(x, &other);
  EXPECT_NE(0, std::memcmp(h.data(), changed.data(), h.size() * 4));
}

TEST(DenoiseNet, WithoutXavierLayersTwoToFourTheLatePlanesStartUnread) {
  // Identity-initialised layers 2-4 read layer 1's outputs only: the network starts as the
  // plain one of the same seed, whatever the late planes hold.
  DenoiseNetConfig c = tiny(Padding::Valid, InitScheme::Identity);
  DenoiseNet plain(c);
  c.late_channels = 2;
  c.late_layers_xavier = false;
  DenoiseNet late(c);
  const Tensor x = test::random_tensor(1, 5, 36, 36, 1);
  const Tensor a = test::random_tensor(1, 2, 36, 36, 2), b = test::random_tensor(1, 2, 36, 36, 3);
  const Tensor y = plain.infer(x), ya = late.infer(x, &a), yb = late.infer(x, &b);
  EXPECT_EQ(0, std::memcmp(y.data(), ya.data(), y.size() * 4));
  EXPECT_EQ(0, std::memcmp(y.data(), yb.data(), y.size() * 4));
}

TEST(DenoiseNet, LatePlanesAreRequiredExactlyWhenConfigured) {
  DenoiseNet late(tiny_with_late(Padding::Same)), plain(tiny(Padding::Same));
  const Tensor x = test::random_tensor(1, 5, 9, 9, 1), planes = test::random_tensor(1, 2, 9, 9, 2);
  EXPECT_THROW(late.infer(x), std::invalid_argument);
  EXPECT_THROW(late.forward(x), std::invalid_argument);
  const Tensor wrong = test::random_tensor(1, 3, 9, 9, 2), small = test::random_tensor(1, 2, 8, 9, 2);
  EXPECT_THROW(late.infer(x, &wrong), std::invalid_argument);
  EXPECT_THROW(late.infer(x, &small), std::invalid_argument);
  EXPECT_THROW(plain.infer(x, &planes), std::invalid_argument);
  EXPECT_NO_THROW(late.infer(x, &planes));
}

TEST(DenoiseNet, GradientsWithLatePlanesMatchFiniteDifferences) {
  DenoiseNet net(tiny_with_late(Padding::Same));
  uint64_t seed = 5;
  for (Parameter* p : net.parameters())
    if (p->name.find("bias") != std::string::npos) test::randomize(p->value, seed++, 0.2f);
  Tensor x = test::random_tensor(1, 5, 7, 8, 6);
  const Tensor late = test::random_tensor(1, 2, 7, 8, 8);
  const Tensor y = net.forward(x, &late);
  const Tensor r = test::random_like(y, 7);
  net.zero_grad();
  const Tensor gx = net.backward(r, true);
  ASSERT_TRUE(gx.same_shape(x));
  auto loss = [&] { return test::dot(net.infer(x, &late), r); };
  test::GradCheckOptions o;
  o.eps = 1e-3;
  o.atol = 1e-3;
  o.max_checks = 40;
  test::expect_gradient("input", x.data(), gx.data(), x.size(), loss, o);
  for (Parameter* p : net.parameters())
    test::expect_gradient(p->name, p->value.data(), p->grad.data(), p->value.size(), loss, o);
}

TEST(DenoiseNet, ActivationsSetAsideGiveTheGradientsOfSeparateSteps) {
  // Two frames forward, their activations set aside, then both backward: the same parameter
  // gradients as forward + backward of each in turn, bit for bit.
  for (int late_channels : {0, 2}) {
    DenoiseNetConfig c = tiny(Padding::Valid);
    c.late_channels = late_channels;
    DenoiseNet net(c);
    const Tensor a = test::random_tensor(1, 5, 36, 37, 1), b = test::random_tensor(1, 5, 36, 37, 2);
    const Tensor late_a = test::random_tensor(1, 2, 36, 37, 3), late_b = test::random_tensor(1, 2, 36, 37, 4);
    const Tensor* la = late_channels ? &late_a : nullptr;
    const Tensor* lb = late_channels ? &late_b : nullptr;
    const Tensor ga = test::random_tensor(1, 3, 4, 5, 5), gb = test::random_tensor(1, 3, 4, 5, 6);
    net.zero_grad();
    net.forward(a, la);
    net.backward(ga);
    net.forward(b, lb);
    net.backward(gb);
    std::vector<Tensor> in_turn;
    for (Parameter* p : net.parameters()) in_turn.push_back(p->grad);
    net.zero_grad();
    net.forward(a, la);
    DenoiseNet::Activations kept_a = net.take_activations();
    net.forward(b, lb);
    DenoiseNet::Activations kept_b = net.take_activations();
    EXPECT_THROW(net.backward(gb), std::logic_error);  // nothing installed
    net.restore_activations(std::move(kept_a));
    net.backward(ga);
    net.restore_activations(std::move(kept_b));
    net.backward(gb);
    const std::vector<Parameter*> params = net.parameters();
    for (size_t i = 0; i < params.size(); ++i)
      EXPECT_EQ(0, std::memcmp(params[i]->grad.data(), in_turn[i].data(), in_turn[i].size() * 4))
          << params[i]->name << " late " << late_channels;
  }
}

TEST(DenoiseNet, DescriptionRoundTrips) {
  DenoiseNetConfig c = tiny(Padding::Same);
  DenoiseNet net(c);
  DenoiseNetConfig back = parse_denoise_net_description(net.describe());
  EXPECT_EQ(back.input_channels, 5);
  EXPECT_EQ(back.first_width, 4);
  EXPECT_EQ(back.width, 3);
  EXPECT_EQ(back.padding, Padding::Same);
  EXPECT_EQ(back.late_channels, 0);
  EXPECT_EQ(parse_denoise_net_description(DenoiseNet(tiny_with_late(Padding::Valid)).describe()).late_channels, 2);
  EXPECT_EQ(DenoiseNet(tiny_with_late(Padding::Valid)).describe(),
            "DenoiseNet(N=5,K=4,width=3,out=3,padding=valid,late=2)");
  EXPECT_THROW(parse_denoise_net_description("DenoiseNet(N=5,K=4,width=3,out=3,padding=valid,late=2,x)"),
               std::runtime_error);
  EXPECT_THROW(parse_denoise_net_description("PatchGan(...)"), std::runtime_error);
  // Sizes from a damaged or hostile checkpoint: refused before anything is allocated, as a
  // bad file (std::runtime_error), also for a zero size.
  EXPECT_THROW(parse_denoise_net_description("DenoiseNet(N=5,K=4,width=2000000000,out=3,padding=same)"),
               std::runtime_error);
  EXPECT_THROW(parse_denoise_net_description("DenoiseNet(N=0,K=4,width=3,out=3,padding=same)"), std::runtime_error);
}

}  // namespace
}  // namespace st
