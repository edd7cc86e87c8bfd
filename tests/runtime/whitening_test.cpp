// Trace whitening (Appendix B): extreme and special values, discrete and constant channels,
// the reference variants, streaming with bounded memory, the statistics file.
#include "runtime/whitening.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

namespace st {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
const float kNaN = std::numeric_limits<float>::quiet_NaN();

WhiteningStats stats_of(const std::vector<float>& v, const WhiteningOptions& o = {}) {
  return compute_whitening({v.data()}, v.size(), o);
}

// 0, 1, ..., 100 (101 distinct values) plus specials.
std::vector<float> ramp_with(std::initializer_list<float> extra) {
  std::vector<float> v;
  for (int i = 0; i <= 100; ++i) v.push_back(static_cast<float>(i));
  v.insert(v.end(), extra);
  return v;
}

TEST(WhiteningTest, PercentileRangeWithGammaMapsToUnitInterval) {
  const WhiteningStats s = stats_of(ramp_with({}));
  const ChannelWhitening& w = s.channels[0];
  // P0 = sorted[floor(0.05*100)] = 5, P1 = sorted[95] = 95, range 5-2*90 .. 95+2*90.
  EXPECT_FALSE(w.discrete);
  EXPECT_FLOAT_EQ(w.lo, -175.0f);
  EXPECT_FLOAT_EQ(w.hi, 275.0f);
  EXPECT_FLOAT_EQ(s.apply(0, -175.0f), -1.0f);
  EXPECT_FLOAT_EQ(s.apply(0, 275.0f), 1.0f);
  EXPECT_NEAR(s.apply(0, 50.0f), 0.0f, 1e-6f);
  EXPECT_FLOAT_EQ(s.apply(0, 1000.0f), 2.0f);   // clamped at apply time
  EXPECT_FLOAT_EQ(s.apply(0, -1000.0f), -2.0f);
}

TEST(WhiteningTest, NanInfAndHugeValuesDoNotDisturbTheRange) {
  const WhiteningStats clean = stats_of(ramp_with({}));
  const WhiteningStats dirty = stats_of(ramp_with({kNaN, kNaN, kInf, -kInf}));
  // Specials are ignored for the statistics: same range as without them.
  EXPECT_EQ(dirty.channels[0].lo, clean.channels[0].lo);
  EXPECT_EQ(dirty.channels[0].hi, clean.channels[0].hi);
  EXPECT_EQ(dirty.apply(0, kNaN), -1.0f);   // NaN -> the low end
  EXPECT_EQ(dirty.apply(0, kInf), 2.0f);    // ±Inf -> the ends
  EXPECT_EQ(dirty.apply(0, -kInf), -2.0f);
  EXPECT_EQ(dirty.apply(0, 1e30f), 2.0f);
  EXPECT_EQ(dirty.apply(0, -1e30f), -2.0f);
  // A few 1e30 outliers (under 5%) leave the percentiles where the data is.
  const WhiteningStats outliers = stats_of(ramp_with({1e30f, 1e30f, -1e30f}));
  EXPECT_LT(outliers.channels[0].hi, 300.0f);
  EXPECT_GT(outliers.channels[0].lo, -200.0f);
  EXPECT_NEAR(outliers.apply(0, 50.0f), 0.0f, 0.02f);
}

TEST(WhiteningTest, ReferenceVariantsClipToObservedAndMapNanToZero) {
  WhiteningOptions o;
  o.clip_to_observed = true;
  o.nan_to_zero = true;
  const WhiteningStats s = stats_of(ramp_with({kNaN}), o);
  EXPECT_FLOAT_EQ(s.channels[0].lo, 0.0f);
  EXPECT_FLOAT_EQ(s.channels[0].hi, 100.0f);
  EXPECT_FLOAT_EQ(s.apply(0, 0.0f), -1.0f);
  EXPECT_FLOAT_EQ(s.apply(0, 100.0f), 1.0f);
  EXPECT_EQ(s.apply(0, kNaN), 0.0f);
  // p and gamma are parameters.
  WhiteningOptions q;
  q.percentile = 10;
  q.gamma = 0;
  const WhiteningStats t = stats_of(ramp_with({}), q);
  EXPECT_FLOAT_EQ(t.channels[0].lo, 10.0f);
  EXPECT_FLOAT_EQ(t.channels[0].hi, 90.0f);
}

TEST(WhiteningTest, ReferenceVariantEdgeCases) {
  WhiteningOptions o;
  o.clip_to_observed = true;
  o.nan_to_zero = true;
  // A constant channel maps to -1 (the paper's variant: 0), with the released unit slope.
  const WhiteningStats c = stats_of({3.5f, 3.5f, 3.5f, kInf}, o);
  EXPECT_EQ(c.apply(0, 3.5f), -1.0f);
  EXPECT_FLOAT_EQ(c.apply(0, 4.0f), 0.0f);
  EXPECT_EQ(stats_of({3.5f, 3.5f}).apply(0, 3.5f), 0.0f);
  // Mostly constant with thin tails: equal percentiles, so the observed [min, max] is the
  // range instead of a constant squashing everything but 7 to the clamp.
  std::vector<float> v(200, 7.0f);
  for (int i = 0; i < 9; ++i) v[static_cast<size_t>(i)] = static_cast<float>(-1 - i);
  for (int i = 0; i < 10; ++i) v[static_cast<size_t>(100 + i)] = static_cast<float>(100 + i);
  const WhiteningStats t = stats_of(v, o);
  EXPECT_FALSE(t.channels[0].discrete);
  EXPECT_FLOAT_EQ(t.channels[0].lo, -9.0f);
  EXPECT_FLOAT_EQ(t.channels[0].hi, 109.0f);
  EXPECT_FLOAT_EQ(t.apply(0, -9.0f), -1.0f);
  EXPECT_FLOAT_EQ(t.apply(0, 109.0f), 1.0f);
  EXPECT_GT(t.apply(0, 100.0f), t.apply(0, 7.0f));  // the tails stay distinguishable
}

TEST(WhiteningTest, DiscreteChannelsAreNotClamped) {
  // 10 distinct values, one of them rare and far away: kept in range, no clamping.
  std::vector<float> v;
  for (int i = 0; i < 1000; ++i) v.push_back(static_cast<float>(i % 9));
  v.push_back(1000.0f);
  v.push_back(kNaN);
  const WhiteningStats s = stats_of(v);
  EXPECT_TRUE(s.channels[0].discrete);
  EXPECT_FLOAT_EQ(s.apply(0, 0.0f), -1.0f);
  EXPECT_FLOAT_EQ(s.apply(0, 1000.0f), 1.0f);
  // An 11th distinct value switches to percentile clamping.
  v.push_back(500.0f);
  EXPECT_FALSE(stats_of(v).channels[0].discrete);
  // The limit is a parameter.
  WhiteningOptions o;
  o.discrete_limit = 3;
  std::vector<float> four{0, 1, 2, 3};
  EXPECT_FALSE(stats_of(four, o).channels[0].discrete);
  // Booleans are discrete: 0 -> -1, 1 -> 1.
  const WhiteningStats b = stats_of({0, 1, 1, 0, 1});
  EXPECT_FLOAT_EQ(b.apply(0, 0.0f), -1.0f);
  EXPECT_FLOAT_EQ(b.apply(0, 1.0f), 1.0f);
}

TEST(WhiteningTest, ConstantAndEmptyChannelsMapToZero) {
  const WhiteningStats s = stats_of({3.5f, 3.5f, 3.5f, kInf});
  EXPECT_EQ(s.apply(0, 3.5f), 0.0f);
  EXPECT_FLOAT_EQ(s.apply(0, 4.0f), 0.5f);  // unit scale around the value
  EXPECT_TRUE(std::isfinite(s.apply(0, kNaN)));
  const WhiteningStats none = stats_of({kNaN, kInf, -kInf});
  for (float x : {0.0f, kNaN, kInf, -kInf, 1e30f}) EXPECT_TRUE(std::isfinite(none.apply(0, x))) << x;
  // Mostly constant with thin tails (19 other values, within the 5% on each side):
  // P0 == P1, treated as constant at P0.
  std::vector<float> v(200, 7.0f);
  for (int i = 0; i < 9; ++i) v[static_cast<size_t>(i)] = static_cast<float>(-1 - i);
  for (int i = 0; i < 10; ++i) v[static_cast<size_t>(100 + i)] = static_cast<float>(100 + i);
  const WhiteningStats c = stats_of(v);
  EXPECT_FALSE(c.channels[0].discrete);
  EXPECT_EQ(c.apply(0, 7.0f), 0.0f);
}

TEST(WhiteningTest, PlanesAgreeWithTheScalarDefinitionAndStayFinite) {
  std::mt19937 rng(3);
  std::normal_distribution<float> n(0.0f, 10.0f);
  const size_t count = 70000, channels = 5;
  std::vector<std::vector<float>> data(channels, std::vector<float>(count));
  for (auto& ch : data)
    for (float& v : ch) v = n(rng);
  data[1][17] = kNaN, data[2][40000] = kInf, data[3][5] = -1e30f, data[4].assign(count, 2.0f);
  std::vector<const float*> in;
  for (auto& ch : data) in.push_back(ch.data());
  const WhiteningStats s = compute_whitening(in, count);
  std::vector<std::vector<float>> out = data;
  std::vector<float*> planes;
  for (auto& ch : out) planes.push_back(ch.data());
  whiten_planes(s, planes, count);
  for (size_t c = 0; c < channels; ++c)
    for (size_t i = 0; i < count; ++i) {
      ASSERT_EQ(out[c][i], s.apply(c, data[c][i])) << c << " " << i;
      ASSERT_TRUE(out[c][i] >= -2.0f && out[c][i] <= 2.0f);
    }
  std::vector<float*> too_few(planes.begin(), planes.begin() + 2);
  EXPECT_THROW(whiten_planes(s, too_few, count), std::invalid_argument);
}

TEST(WhiteningTest, StreamingIsExactOnSmallDataAndCloseOnLarge) {
  // Small: three tiles, fewer values than the reservoir: identical to one pass.
  std::vector<float> all;
  for (int i = 0; i < 3000; ++i) all.push_back(std::sin(0.37f * i) * 20 + (i % 97 == 0 ? 1e6f : 0.0f));
  WhiteningAccumulator acc(1);
  for (int t = 0; t < 3; ++t) acc.add({all.data() + t * 1000}, 1000);
  const WhiteningStats streamed = acc.finish(), direct = stats_of(all);
  EXPECT_EQ(acc.values_per_channel(), 3000u);
  EXPECT_EQ(streamed.channels[0].lo, direct.channels[0].lo);
  EXPECT_EQ(streamed.channels[0].hi, direct.channels[0].hi);

  // Large: 400k uniform values through a 4096-value reservoir: percentiles within 1%.
  WhiteningOptions o;
  o.reservoir_size = 4096;
  o.gamma = 0;
  WhiteningAccumulator big(2, o);
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<float> a(10000), b(10000);
  for (int t = 0; t < 40; ++t) {
    for (size_t i = 0; i < a.size(); ++i) a[i] = u(rng), b[i] = t < 20 ? 0.0f : 1.0f;  // b: drifts over tiles
    big.add({a.data(), b.data()}, a.size());
  }
  const WhiteningStats s = big.finish();
  EXPECT_NEAR(s.channels[0].lo, 0.05f, 0.01f);
  EXPECT_NEAR(s.channels[0].hi, 0.95f, 0.01f);
  EXPECT_TRUE(s.channels[1].discrete);  // min/max and distinct values are exact over all tiles
  EXPECT_EQ(s.channels[1].lo, 0.0f);
  EXPECT_EQ(s.channels[1].hi, 1.0f);
}

// Three tiles of channels in every regime: many values (more than the reservoir holds),
// drifting, discrete in every tile but not over all, NaN and ±Inf.
std::vector<std::vector<float>> sharding_tile(int t, size_t n) {
  std::vector<std::vector<float>> planes(4, std::vector<float>(n));
  std::mt19937 rng(77 + t);
  std::normal_distribution<float> normal(float(t), 1.0f + float(t));
  for (size_t i = 0; i < n; ++i) {
    planes[0][i] = normal(rng);
    planes[1][i] = float(t) * 10 + float(i % 4);  // 4 values per tile, 4 tiles: 16 distinct
    planes[2][i] = i % 5 == 0 ? kNaN : i % 7 == 0 ? -kInf : std::sin(0.1f * float(i + t * n));
    planes[3][i] = float(i % 3);                   // discrete over every tile
  }
  return planes;
}

WhiteningStats finish_shards(const std::vector<int>& owner, int shards, size_t n, const WhiteningOptions& o) {
  std::vector<WhiteningAccumulator> acc;
  for (int s = 0; s < shards; ++s) acc.emplace_back(4, o);
  for (size_t t = 0; t < owner.size(); ++t) {
    const auto planes = sharding_tile(int(t), n);
    const std::vector<const float*> p{planes[0].data(), planes[1].data(), planes[2].data(), planes[3].data()};
    for (int s = 0; s < shards; ++s) s == owner[t] ? acc[size_t(s)].add(p, n) : acc[size_t(s)].skip(n);
  }
  for (int s = 1; s < shards; ++s) acc[0].merge(acc[size_t(s)].serialize());
  return acc[0].finish();
}

TEST(WhiteningTest, ShardedAccumulationGivesExactlyTheSerialStatistics) {
  WhiteningOptions o;
  o.reservoir_size = 1000;  // each tile alone overflows it
  const size_t n = 1500;
  const std::vector<int> serial(4, 0), two{0, 1, 1, 0}, three{2, 0, 1, 2};
  const WhiteningStats expected = finish_shards(serial, 1, n, o);
  for (const auto& [owner, shards] : {std::pair{two, 2}, std::pair{three, 3}}) {
    const WhiteningStats got = finish_shards(owner, shards, n, o);
    ASSERT_EQ(got.size(), expected.size());
    for (size_t c = 0; c < got.size(); ++c) {
      EXPECT_EQ(got.channels[c].lo, expected.channels[c].lo) << "channel " << c << ", " << shards << " shards";
      EXPECT_EQ(got.channels[c].hi, expected.channels[c].hi) << "channel " << c;
      EXPECT_EQ(got.channels[c].discrete, expected.channels[c].discrete) << "channel " << c;
    }
  }
  EXPECT_FALSE(expected.channels[1].discrete);
  EXPECT_TRUE(expected.channels[3].discrete);
}

TEST(WhiteningTest, ShardsThatDoNotFitTogetherAreRefused) {
  const std::vector<float> v(100, 1.0f);
  WhiteningAccumulator a(1), b(1), other_tiles(1), wide(2);
  a.add({v.data()}, v.size());
  b.skip(v.size());
  EXPECT_THROW(b.finish(), std::logic_error);  // its values were never merged
  other_tiles.skip(50);
  wide.skip(100);
  EXPECT_THROW(a.merge(other_tiles.serialize()), std::invalid_argument);
  EXPECT_THROW(a.merge(wide.serialize()), std::invalid_argument);
  EXPECT_THROW(a.merge(a.serialize()), std::invalid_argument);  // the same tile twice
  const std::string state = a.serialize();
  EXPECT_THROW(b.merge(state.substr(0, state.size() - 3)), std::invalid_argument);
  EXPECT_THROW(b.merge("not a shard"), std::invalid_argument);
  b.merge(state);
  EXPECT_EQ(b.finish().channels[0].lo, a.finish().channels[0].lo);
}

std::string temp_path(const std::string& name) { return std::string(SHADETRACE_BINARY_DIR) + "/" + name; }

TEST(WhiteningTest, StatsFileRoundTripsExactly) {
  WhiteningOptions o;
  o.nan_to_zero = true;
  o.percentile = 2.5;
  std::vector<float> a = ramp_with({kNaN}), b{0, 1, 0, 1}, c{0.1f, 0.2f, 0.3f, 1e-30f};
  b.resize(a.size(), 1), c.resize(a.size(), 0.7f);
  WhiteningStats s = compute_whitening({a.data(), b.data(), c.data()}, a.size(), o);
  s.tag = "mandelbrot trace 1234abcd";
  const std::string path = temp_path("whitening_roundtrip.txt");
  s.save(path);
  const WhiteningStats r = WhiteningStats::load(path);
  EXPECT_EQ(r.tag, s.tag);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r.options.percentile, 2.5);
  EXPECT_TRUE(r.options.nan_to_zero);
  for (size_t ch = 0; ch < 3; ++ch) {
    EXPECT_EQ(r.channels[ch].lo, s.channels[ch].lo);
    EXPECT_EQ(r.channels[ch].hi, s.channels[ch].hi);
    EXPECT_EQ(r.channels[ch].scale, s.channels[ch].scale);
    EXPECT_EQ(r.channels[ch].bias, s.channels[ch].bias);
    EXPECT_EQ(r.channels[ch].nan_value, s.channels[ch].nan_value);
    EXPECT_EQ(r.channels[ch].discrete, s.channels[ch].discrete);
    for (float x : {-3.0f, 0.5f, 77.0f, kNaN, kInf}) EXPECT_EQ(r.apply(ch, x), s.apply(ch, x));
  }
  EXPECT_NO_THROW(r.require_compatible(3, "mandelbrot trace 1234abcd", path));
  std::remove(path.c_str());
  EXPECT_FALSE(std::ifstream(path + ".tmp").good());  // no temporary left behind
}

std::string load_error(const std::string& path) {
  try {
    WhiteningStats::load(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no error";
}

TEST(WhiteningTest, CorruptOrMismatchedFilesAreRejectedNamingTheFile) {
  const std::vector<float> v = ramp_with({});
  WhiteningStats s = stats_of(v);
  s.tag = "shader A";
  const std::string path = temp_path("whitening_corrupt.txt");
  s.save(path);
  std::string text;
  {
    std::ifstream in(path);
    std::stringstream b;
    b << in.rdbuf();
    text = b.str();
  }
  auto write = [&](const std::string& t) { std::ofstream(path, std::ios::trunc) << t; };

  std::string flipped = text;
  flipped[flipped.find("0x")] = '1';  // one changed digit
  write(flipped);
  EXPECT_EQ(load_error(path), path + ": corrupt whitening statistics (checksum mismatch)");

  write(text.substr(0, text.size() / 2));  // truncated
  EXPECT_EQ(load_error(path), path + ": corrupt whitening statistics (no checksum)");

  write("hello\n");
  EXPECT_EQ(load_error(path), path + ": corrupt whitening statistics (not a whitening statistics file)");

  std::string v2 = text;
  v2.replace(0, std::string("shadetrace-whitening 1").size(), "shadetrace-whitening 2");
  write(v2);
  EXPECT_EQ(load_error(path), path + ": whitening statistics version 2, expected 1");

  std::remove(path.c_str());
  EXPECT_EQ(load_error(path), path + ": cannot read whitening statistics");

  try {
    s.require_compatible(200, "", path);
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), path + ": whitening statistics are for 1 channels, the input has 200");
  }
  try {
    s.require_compatible(1, "shader B", path);
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), path + ": whitening statistics are for 'shader A', not 'shader B'");
  }
}

}  // namespace
}  // namespace st
