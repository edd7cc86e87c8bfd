// Philox known answers, and the statistics of the Gaussian jitter the renderer draws.
#include "runtime/rng.h"

#include <cmath>
#include <algorithm>
#include <cstring>
#include <set>
#include <vector>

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

TEST(Jitter, RowVersionIsBitIdenticalToPerPixelCalls) {
  std::vector<float> n1(1000), n2(1000);
  sample_jitter_row(11, 2, -20, -3, 1000, 9, n1.data(), n2.data());
  for (int i = 0; i < 1000; ++i) {
    const NormalPair j = sample_jitter(11, 2, pixel_index(-20 + i, -3), 9);
    ASSERT_EQ(std::memcmp(&j.n1, &n1[size_t(i)], 4), 0) << i;
    ASSERT_EQ(std::memcmp(&j.n2, &n2[size_t(i)], 4), 0) << i;
  }
}

// The 16-lane AVX-512 row path and its scalar tail against sample_jitter over many keys
// (large seeds, frames, samples, negative and huge coordinates) and every width up to 40.
TEST(Jitter, RowVersionIsBitIdenticalOverKeysAndWidths) {
  std::vector<float> n1(4096), n2(4096);
  size_t checked = 0;
  for (int trial = 0; trial < 120; ++trial) {
    const uint64_t seed = 0x9E3779B97F4A7C15ull * uint64_t(trial + 1);
    const int frame = trial * 7 - 100, y = trial * 1000003 - 50000000, x0 = -trial * 37 + (trial % 3) * 1000000000;
    const uint32_t sample = uint32_t(trial) * 2654435761u;
    const int width = trial < 40 ? trial + 1 : 16 * trial + trial % 16;
    sample_jitter_row(seed, frame, x0, y, width, sample, n1.data(), n2.data());
    for (int i = 0; i < width; ++i) {
      const NormalPair j = sample_jitter(seed, frame, pixel_index(x0 + i, y), sample);
      ASSERT_EQ(std::memcmp(&j.n1, &n1[size_t(i)], 4), 0) << trial << " " << i;
      ASSERT_EQ(std::memcmp(&j.n2, &n2[size_t(i)], 4), 0) << trial << " " << i;
      ++checked;
    }
  }
  EXPECT_GT(checked, 100000u);
}

// The library-free Box-Muller against the C library on the same uniforms: the normals are
// exact up to float rounding: error below 1e-6 relative to max(1, radius).
TEST(Jitter, NormalsAgreeWithLibmBoxMuller) {
  double worst = 0;
  for (uint32_t k = 0; k < 200000; ++k) {
    const SampleBits r = sample_random_bits(3, 0, pixel_index(int(k), 1), 0);
    const double u1 = (double(r[0] >> 9) + 0.5) * 0x1p-23, u2 = double(r[1] >> 8) * 0x1p-24;
    const double radius = std::sqrt(-2.0 * std::log(u1)), angle = 2.0 * 3.14159265358979323846 * u2;
    const NormalPair j = sample_jitter(3, 0, pixel_index(int(k), 1), 0);
    const double scale = std::max(1.0, radius);  // float rounding grows with the radius
    worst = std::max({worst, std::abs(j.n1 - radius * std::cos(angle)) / scale,
                      std::abs(j.n2 - radius * std::sin(angle)) / scale});
  }
  EXPECT_LT(worst, 1e-6);
}

// The two pixels of a pair take different words of one Philox block: their values are
// those words' (not a copy), and neighbours are uncorrelated, in and across pairs and
// across x = 0, where the arithmetic pair index goes from -1 to 0.
TEST(Jitter, PixelPairsTakeTheirOwnWordsAndAreIndependent) {
  const PhiloxCounter block = philox4x32({5, uint32_t(21 >> 1), 7, 2}, {9, 0});
  EXPECT_EQ(sample_random_bits(9, 2, pixel_index(20, 7), 5), (SampleBits{block[0], block[1]}));
  EXPECT_EQ(sample_random_bits(9, 2, pixel_index(21, 7), 5), (SampleBits{block[2], block[3]}));
  const PhiloxCounter minus = philox4x32({5, ~0u, 7, 2}, {9, 0});  // pair -1: pixels -2, -1
  EXPECT_EQ(sample_random_bits(9, 2, pixel_index(-2, 7), 5), (SampleBits{minus[0], minus[1]}));
  EXPECT_EQ(sample_random_bits(9, 2, pixel_index(-1, 7), 5), (SampleBits{minus[2], minus[3]}));
  double in_pair = 0, across = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const int x = 2 * (i % 1000) - 1000, y = i / 1000;
    const float a = sample_jitter(3, 1, pixel_index(x, y), 0).n1, b = sample_jitter(3, 1, pixel_index(x + 1, y), 0).n1,
                c = sample_jitter(3, 1, pixel_index(x + 2, y), 0).n1;
    ASSERT_NE(a, b) << x << " " << y;
    in_pair += double(a) * b;
    across += double(b) * c;
  }
  EXPECT_NEAR(in_pair / n, 0.0, 0.015);  // standard error 1 / sqrt(n) = 0.0022
  EXPECT_NEAR(across / n, 0.0, 0.015);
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
