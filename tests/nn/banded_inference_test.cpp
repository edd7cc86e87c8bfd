// SPDX-License-Identifier: MIT
// Banded inference (nn/banded_inference.h): bands of input rows, in any sizes and order, give
// the same bits as whole-image inference, in fp32 and (where the CPU has it) bf16, with and
// without a temporal model's late planes; a band that does not fit is refused.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "nn/banded_inference.h"
#include "nn/bf16_net.h"
#include "nn/conv_kernel_bf16.h"
#include "nn/model.h"
#include "test_util.h"

namespace st {
namespace {

// Rows [row0, row0 + rows) of x.
Tensor rows_of(const Tensor& x, int row0, int rows) {
  Tensor band(x.n(), x.c(), rows, x.w());
  for (int b = 0; b < x.n(); ++b)
    for (int c = 0; c < x.c(); ++c)
      std::memcpy(band.plane(b, c), x.plane(b, c) + size_t(row0) * x.w(), sizeof(float) * rows * x.w());
  return band;
}

// Feeds x to `run` in bands of the given heights, last band first.
Tensor feed(BandedInference& run, const Tensor& x, const std::vector<int>& heights) {
  std::vector<int> starts;
  int row = 0;
  for (int h : heights) starts.push_back(row), row += h;
  EXPECT_EQ(row, x.h());
  for (size_t k = heights.size(); k-- > 0;) run.add_rows(rows_of(x, starts[k], heights[k]), starts[k]);
  return run.finish();
}

bool same_bits(const Tensor& a, const Tensor& b) {
  return a.shape_string() == b.shape_string() && std::memcmp(a.data(), b.data(), sizeof(float) * a.size()) == 0;
}

DenoiseNetConfig net_config(int late) {
  DenoiseNetConfig c;
  c.input_channels = 23;
  c.init = InitScheme::Xavier;
  c.seed = 5;
  c.late_channels = late;
  return c;
}

const std::vector<int> kBands = {1, 7, 16, 0, 20};  // 44 rows, one band empty

TEST(BandedInference, Fp32BandsGiveTheWholeImagesBits) {
  for (int late_channels : {0, 12}) {
    DenoiseNet net(net_config(late_channels));
    const Tensor x = test::random_tensor(2, 23, 44, 57, 1), late = test::random_tensor(2, 12, 44, 57, 2);
    const Tensor* l = late_channels ? &late : nullptr;
    const Tensor whole = net.infer(x, l);
    auto run = banded_inference(net, 2, 44, 57, l);
    EXPECT_TRUE(same_bits(feed(*run, x, kBands), whole)) << "late planes: " << late_channels;
  }
}

TEST(BandedInference, Bf16BandsGiveTheWholeImagesBits) {
  if (!kernel::bf16_available()) GTEST_SKIP() << "no AVX-512 BF16 on this CPU";
  for (int late_channels : {0, 12}) {
    DenoiseNet net(net_config(late_channels));
    const Bf16DenoiseNet half(net);
    const Tensor x = test::random_tensor(1, 23, 44, 1100, 3), late = test::random_tensor(1, 12, 44, 1100, 4);
    const Tensor* l = late_channels ? &late : nullptr;
    const Tensor whole = half.infer(x, l);
    auto run = half.banded(1, 44, 1100, l);
    EXPECT_TRUE(same_bits(feed(*run, x, kBands), whole)) << "late planes: " << late_channels;
  }
}

TEST(BandedInference, BandsThatDoNotFitAreRefused) {
  DenoiseNet net(net_config(0));
  auto run = banded_inference(net, 1, 40, 40);
  EXPECT_THROW(run->add_rows(test::random_tensor(1, 23, 8, 39, 1), 0), std::invalid_argument);   // width
  EXPECT_THROW(run->add_rows(test::random_tensor(1, 23, 8, 40, 1), 36), std::invalid_argument);  // past the end
  EXPECT_THROW(run->add_rows(test::random_tensor(1, 22, 8, 40, 1), 0), std::invalid_argument);   // channels
  if (!kernel::bf16_available()) return;
  const Bf16DenoiseNet half(net);
  auto run16 = half.banded(1, 40, 40);
  EXPECT_THROW(run16->add_rows(test::random_tensor(1, 23, 8, 40, 1), 33), std::invalid_argument);
  EXPECT_THROW(run16->add_rows(test::random_tensor(1, 22, 8, 40, 1), 0), std::invalid_argument);
  const Tensor late = test::random_tensor(1, 12, 40, 40, 2);
  EXPECT_THROW(half.banded(1, 40, 40, &late), std::invalid_argument);  // this net takes no late planes
}

}  // namespace
}  // namespace st
