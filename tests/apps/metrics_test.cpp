// PSNR, SSIM and ꟻLIP against golden values computed once by scikit-image and the
// flip-evaluator package (tests/apps/data/make_metric_goldens.py) on fixed images.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/lib/image/flip.h"
#include "apps/lib/image/metrics.h"

namespace st {
namespace {

struct Goldens {
  int width = 0, height = 0;
  std::map<std::string, std::vector<float>> images;
  nlohmann::json json;
};

const Goldens& goldens() {
  static const Goldens g = [] {
    Goldens g;
    const std::string dir = std::string(SHADETRACE_SOURCE_DIR) + "/tests/apps/data/";
    std::ifstream js(dir + "metric_goldens.json");
    g.json = nlohmann::json::parse(js);
    g.width = g.json["width"];
    g.height = g.json["height"];
    std::ifstream raw(dir + "metric_images.f32", std::ios::binary);
    const size_t count = size_t(3) * g.width * g.height;
    for (const auto& name : g.json["images"]) {
      std::vector<float> img(count);
      raw.read(reinterpret_cast<char*>(img.data()), std::streamsize(count * sizeof(float)));
      g.images[name.get<std::string>()] = std::move(img);
    }
    EXPECT_TRUE(raw.good());
    return g;
  }();
  return g;
}

RgbView view(const std::string& name) {
  const Goldens& g = goldens();
  return {g.images.at(name), g.width, g.height};
}

class MetricGoldenTest : public ::testing::TestWithParam<std::string> {};

TEST_P(MetricGoldenTest, PsnrMatchesScikitImage) {
  const double expected = goldens().json["tests"][GetParam()]["psnr"];
  EXPECT_NEAR(psnr(view("reference"), view(GetParam())), expected, 1e-9);
}

TEST_P(MetricGoldenTest, SsimMatchesScikitImageDefaults) {
  const auto& t = goldens().json["tests"][GetParam()];
  EXPECT_NEAR(ssim(view("reference"), view(GetParam())), t["ssim"].get<double>(), 1e-9);
  SsimOptions paper_range;
  paper_range.data_range = 2.0;
  EXPECT_NEAR(ssim(view("reference"), view(GetParam()), paper_range), t["ssim_range2"].get<double>(), 1e-9);
}

TEST_P(MetricGoldenTest, FlipMatchesFlipEvaluator) {
  const auto& t = goldens().json["tests"][GetParam()];
  const FlipResult r = flip_ldr(view("reference"), view(GetParam()), 67.0);
  // flip-evaluator computes in float32; we compute in double.
  EXPECT_NEAR(r.mean, t["flip"].get<double>(), 2e-5);
  const auto& probe = goldens().json["probe_pixels"];
  for (size_t i = 0; i < probe.size(); ++i) {
    const int row = probe[i][0], col = probe[i][1];
    EXPECT_NEAR(r.map[size_t(row) * goldens().width + col], t["flip_probe"][i].get<double>(), 1e-4)
        << "pixel row " << row << " col " << col;
  }
}

INSTANTIATE_TEST_SUITE_P(FixedImages, MetricGoldenTest, ::testing::Values("noisy", "blurred", "shifted", "salt"));

TEST(MetricsTest, IdenticalImagesAreperfect) {
  const RgbView ref = view("reference");
  EXPECT_TRUE(std::isinf(psnr(ref, ref)));
  EXPECT_NEAR(ssim(ref, ref), 1.0, 1e-12);
  EXPECT_EQ(flip_ldr(ref, ref).mean, 0.0);
}

TEST(MetricsTest, MismatchedSizesAreRejected) {
  const RgbView ref = view("reference");
  const RgbView cropped{ref.data.subspan(0, size_t(3) * 10 * 10), 10, 10};
  EXPECT_THROW(psnr(ref, cropped), std::invalid_argument);
  EXPECT_THROW(ssim(ref, cropped), std::invalid_argument);
  EXPECT_THROW(flip_ldr(ref, cropped), std::invalid_argument);
  const std::vector<float> tiny(3 * 5 * 5, 0.5f);
  EXPECT_THROW(ssim({tiny, 5, 5}, {tiny, 5, 5}), std::invalid_argument);
}

TEST(MetricsTest, QuantizeRoundsToTheEightBitGridAndClips) {
  const std::vector<float> v{-0.2f, 0.0f, 0.5f, 1.0f, 1.7f, NAN};
  const std::vector<float> q = quantize_8bit(v);
  EXPECT_EQ(q[0], 0.0f);
  EXPECT_FLOAT_EQ(q[2], 128.0f / 255.0f);
  EXPECT_EQ(q[3], 1.0f);
  EXPECT_EQ(q[4], 1.0f);
  EXPECT_EQ(q[5], 0.0f);
}

}  // namespace
}  // namespace st
