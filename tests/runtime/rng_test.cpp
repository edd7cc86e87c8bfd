// Philox known answers, and the statistics of the Gaussian jitter the renderer draws.
#include "runtime/rng.h"

#include <cmath>
#include <set>

#include <gtest/gtest.h>

namespace st {
namespace {

// Known-answer vectors of Philox-4x32-10 (Random123's kat_vectors).
TEST(Philox, KnownAnswers) {
  EXPECT_EQ(philox4x32({0, 0, 0, 0}, {0, 0}), (PhiloxCounter{0x6627e8d5u, 0xe169c58du, 0xbc57ac4cu, 0x9b00dbd8u}));
  EXPECT_EQ(philox4x32({~0u, ~0u, ~0u, ~0u}, {~0u, ~0u}),
            (PhiloxCounter{0x408f276du, 0x41c83b0eu, 0xa20bc7c6u, 0x6d5451fdu}));
  EXPECT_EQ(philox4x32({0x243f6a88u, 0x85a308d3u, 0x13198a2eu, 0x03707344u}, {0xa4093822u, 0x299f31d0u}),
            (PhiloxCounter{0xd16cfe09u, 0x94fdccebu, 0x5001e420u, 0x24126ea1u}));
}

TEST(Jitter, SameKeySameValueDifferentKeyDifferentValue) {
  const NormalPair a = sample_jitter(7, 3, pixel_index(10, 20), 5);
  const NormalPair b = sample_jitter(7, 3, pixel_index(10, 20), 5);
  EXPECT_EQ(a.n1, b.n1);
  EXPECT_EQ(a.n2, b.n2);
  std::set<float> seen;
  seen.insert(a.n1);
  seen.insert(sample_jitter(8, 3, pixel_index(10, 20), 5).n1);   // seed
  seen.insert(sample_jitter(7, 4, pixel_index(10, 20), 5).n1);   // frame
  seen.insert(sample_jitter(7, 3, pixel_index(11, 20), 5).n1);   // x
  seen.insert(sample_jitter(7, 3, pixel_index(10, 21), 5).n1);   // y
  seen.insert(sample_jitter(7, 3, pixel_index(10, 20), 6).n1);   // sample
  seen.insert(sample_jitter(7, 3, pixel_index(-10, 20), 5).n1);  // margin pixel
  EXPECT_EQ(seen.size(), 7u);
}

TEST(Jitter, PixelIndexIsInjectiveAcrossRowsAndMargins) {
  // A margin pixel past the right border must not share a key with the next row's start.
  EXPECT_NE(pixel_index(960, 0), pixel_index(0, 1));
  EXPECT_NE(pixel_index(-1, 1), pixel_index(959, 0));
}

// 400k samples over a 640x625 pixel grid: mean and standard deviation of sigma * n for
// sigma = 0.3 (the standard error of the mean is 0.3/sqrt(400k) = 4.7e-4 and of the std
// about 3.4e-4, so the tolerances below are more than 5 standard errors), the n1-n2
// correlation, and the two-sigma tail mass of N(0,1) (4.55%).
TEST(Jitter, GaussianStatisticsOfTheSubPixelOffset) {
  const double sigma = 0.3;
  double sum = 0, sum2 = 0, cross = 0;
  size_t tails = 0, count = 0;
  for (int y = 0; y < 625; ++y)
    for (int x = 0; x < 640; ++x) {
      const NormalPair j = sample_jitter(42, 0, pixel_index(x, y), 0);
      for (double v : {sigma * j.n1, sigma * j.n2}) {
        sum += v;
        sum2 += v * v;
        tails += std::abs(v) > 2 * sigma;
        ++count;
      }
      cross += double(j.n1) * j.n2;
    }
  const double mean = sum / count, sd = std::sqrt(sum2 / count - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.003);
  EXPECT_NEAR(sd, 0.3, 0.002);
  EXPECT_NEAR(cross / (count / 2), 0.0, 0.01);
  EXPECT_NEAR(double(tails) / count, 0.0455, 0.002);
}

TEST(Jitter, SuccessiveSamplesOfOnePixelAreIndependent) {
  double sum = 0, lag1 = 0, prev = 0;
  const int n = 100000;
  for (int k = 0; k < n; ++k) {
    const double v = sample_jitter(1, 0, pixel_index(3, 4), uint32_t(k)).n1;
    sum += v;
    if (k) lag1 += v * prev;
    prev = v;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.02);
  EXPECT_NEAR(lag1 / (n - 1), 0.0, 0.02);
}

}  // namespace
}  // namespace st
