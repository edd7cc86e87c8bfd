// bf16 inference of a trained model (issue 18): on a test image of the suite, the committed
// cpu-preset mandelbrot trace model's bf16 output is within 45 dB PSNR of its fp32 output; an
// unavailable bf16 is refused with the reason, and auto falls back to fp32. The comparison is
// skipped on a CPU without AVX-512 BF16 (bench_bf16_inference measures every committed model).
#include <gtest/gtest.h>

#include <string>

#include "apps/lib/image/metrics.h"
#include "apps/lib/learn/dataset.h"
#include "apps/lib/learn/evaluation.h"
#include "nn/conv_kernel_bf16.h"
#include "nn/simd.h"

namespace st {
namespace {

const std::string kModel = std::string(SHADETRACE_SOURCE_DIR) + "/experiments/denoise/runs/cpu/mandelbrot/trace-s1";

TEST(Bf16Inference, TrainedModelWithin45DbOfFp32) {
  if (!kernel::bf16_available()) GTEST_SKIP() << "no AVX-512 BF16 on this CPU";
  const LoadedDenoiser fp32(kModel, "", 0, Precision::Fp32), bf16(kModel, "", 0, Precision::Auto);
  ASSERT_EQ(bf16.precision(), Precision::Bf16);
  ASSERT_EQ(fp32.precision(), Precision::Fp32);
  const auto views = test_views(fp32.scene(), fp32.config(), "similar");
  ASSERT_GE(views.size(), 2u);
  const uint64_t seed = derive_seed(fp32.config().data_seed, "test-input", test_view_id("similar", 1));
  const auto a = fp32.denoise(views[1], seed), b = bf16.denoise(views[1], seed);
  ASSERT_EQ(a.output.size(), b.output.size());
  const int W = fp32.window().width, H = fp32.window().height;
  const double db = psnr({a.output, W, H}, {b.output, W, H});
  EXPECT_GE(db, 45.0);
  EXPECT_LT(db, 200.0) << "the bf16 output should differ from the fp32 one (is bf16 running?)";
}

TEST(Bf16Inference, UnavailableBf16IsRefusedAndAutoFallsBack) {
  const kernel::Isa before = kernel::active_isa();
  kernel::set_isa(kernel::Isa::Generic);  // as SHADETRACE_SIMD=generic: no bf16 kernels
  try {
    EXPECT_EQ(LoadedDenoiser(kModel, "", 1, Precision::Auto).precision(), Precision::Fp32);
    EXPECT_THROW(LoadedDenoiser(kModel, "", 1, Precision::Bf16), std::invalid_argument);
  } catch (...) {
    kernel::set_isa(before);
    throw;
  }
  kernel::set_isa(before);
}

}  // namespace
}  // namespace st
