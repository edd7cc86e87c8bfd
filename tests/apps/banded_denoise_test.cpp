// Band-by-band denoising (LoadedDenoiser::set_banded, nn/banded_inference.h): on committed
// models (per-frame and temporal mandelbrot and defocus-blur mandelbulb models of the quick
// preset), rendering and
// feeding the network by bands of rows gives the same output, seen colour and input colour,
// bit for bit, as the whole input at once, in fp32 and, where the CPU has it, bf16.
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include <cstdlib>
#include <filesystem>

#include "apps/lib/learn/dataset.h"
#include "apps/lib/learn/evaluation.h"
#include "nn/conv_kernel_bf16.h"
#include "runtime/exr_io.h"

namespace st {
namespace {

const std::string kRuns = std::string(SHADETRACE_SOURCE_DIR) + "/experiments/";

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(float) * a.size()) == 0;
}
bool same_bits(const Tensor& a, const Tensor& b) {
  return a.shape_string() == b.shape_string() && std::memcmp(a.data(), b.data(), sizeof(float) * a.size()) == 0;
}

void expect_same(const LoadedDenoiser::Result& banded, const LoadedDenoiser::Result& whole) {
  EXPECT_TRUE(same_bits(banded.output, whole.output));
  EXPECT_TRUE(same_bits(banded.input_colour, whole.input_colour));
  EXPECT_TRUE(same_bits(banded.seen.colour, whole.seen.colour));
  EXPECT_EQ(banded.outside.trace, whole.outside.trace);
  EXPECT_EQ(banded.outside.trace_values, whole.outside.trace_values);
  EXPECT_EQ(banded.outside.features, whole.outside.features);
  EXPECT_GT(banded.outside.trace_values + banded.outside.feature_values, 0u);
  EXPECT_GT(banded.network_seconds, 0.0);
  EXPECT_GT(banded.render_seconds, 0.0);
}

std::vector<Precision> precisions() {
  std::vector<Precision> p{Precision::Fp32};
  if (kernel::bf16_available()) p.push_back(Precision::Bf16);
  return p;
}

TEST(BandedDenoise, PerFrameModelGivesTheSameBits) {
  for (Precision precision : precisions()) {
    LoadedDenoiser denoiser(kRuns + "denoise/runs/quick-base/mandelbrot/trace-s1", "", 0, precision);
    const auto views = test_views(denoiser.scene(), denoiser.config(), "similar");
    const uint64_t seed = derive_seed(denoiser.config().data_seed, "test-input", test_view_id("similar", 0));
    const auto banded = denoiser.denoise(views[0], seed);
    denoiser.set_banded(false);
    expect_same(banded, denoiser.denoise(views[0], seed));
  }
}

TEST(BandedDenoise, BlurModelWithItsConditionPlaneGivesTheSameBits) {
  // Defocus blur reads a blur-size plane normalised over the whole window: each band gets
  // its slice of that plane, not one normalised over the band.
  for (Precision precision : precisions()) {
    LoadedDenoiser denoiser(kRuns + "denoise/runs/quick-blur/mandelbulb/trace-s1", "", 0, precision);
    ASSERT_FALSE(denoiser.task().conditions.empty());
    const auto views = test_views(denoiser.scene(), denoiser.config(), "similar");
    const auto banded = denoiser.denoise(views[0], 11);
    denoiser.set_banded(false);
    expect_same(banded, denoiser.denoise(views[0], 11));
  }
}

TEST(BandedDenoise, TemporalModelGivesTheSameBits) {
  for (Precision precision : precisions()) {
    LoadedDenoiser denoiser(kRuns + "temporal/runs/quick/mandelbrot/trace-s1", "", 0, precision);
    const auto views = test_views(denoiser.scene(), denoiser.config(), "similar");
    const size_t pixels = size_t(3) * denoiser.window().width * denoiser.window().height;
    std::vector<float> grey(pixels, 0.5f);
    const auto older = denoiser.given(views[0], 1, grey), newer = denoiser.given(views[0], 2, grey);
    const auto banded = denoiser.denoise(views[0], 3, &older.seen, &newer.seen);
    denoiser.set_banded(false);
    expect_same(banded, denoiser.denoise(views[0], 3, &older.seen, &newer.seen));
  }
}

TEST(BandedDenoise, InferWithAndWithoutWholeInputWritesTheSameImage) {
  const std::string infer = std::string(SHADETRACE_BINARY_DIR) + "/apps/infer";
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "shadetrace_banded_infer";
  std::filesystem::create_directories(dir);
  std::vector<Frame> frames;
  for (const char* mode : {"", " --whole-input"}) {
    const std::string out = (dir / (std::string(*mode ? "whole" : "bands") + ".exr")).string();
    const std::string cmd = infer + " --model " + kRuns + "denoise/runs/quick-base/mandelbrot/trace-s1" +
                            " --test-set similar --index 0 --threads 2 -o " + out + mode + " > /dev/null";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    frames.push_back(read_exr(out));
  }
  EXPECT_TRUE(same_bits(frames[0].color, frames[1].color));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace st
