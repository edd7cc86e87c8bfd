// The whole pipeline against Mesa (issue 3): compile each shader of shaders/conformance/,
// render it with Renderer at 960x640 (geometry none, 1 spp, sigma 0 so fragCoord is the
// exact pixel centre, see runtime/render.h), and compare every pixel with Mesa llvmpipe's
// render of the same source. Same Mesa-calibrated bar as the compiler's conformance test:
// the share of pixels within 2e-3 of llvmpipe in R, G and B must be at least softpipe's
// share against llvmpipe and at least 99% on shaders without sine-based hashes.
//
// softpipe is far too slow for CI on a full 960x640 frame of the heavier shaders,
// so the "at least softpipe" comparison is made on a matched sample: the 192x128 grid of
// pixel centres at every 5th column and row (24576 pixels), where both softpipe's and
// our share against llvmpipe are measured. The 99% bar is checked on the full frame. Both
// floating-point modes (compiler/fp_mode.h) are held to these bars; the bit-exact shares are
// printed too (bench_fp_agreement prints them for softpipe as well).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "compiler/compile.h"
#include "runtime/render.h"
#include "tests/tools/conformance_suite.h"
#include "tests/tools/mesa_oracle.h"

namespace st {
namespace {

namespace fs = std::filesystem;
using tools::MesaResult;
using tools::MesaSampling;
using tools::subsample;
using tools::to_mesa_layout;

constexpr float kTolerance = tools::kConformanceTolerance;
constexpr double kBarWithoutSineHash = tools::kConformanceBarWithoutSineHash;
constexpr float kTime = tools::kConformanceTime;
using tools::conformance_shaders;
using tools::mesa_render_binary;
constexpr int kWidth = 960, kHeight = 640;
constexpr int kGridStride = 5;

MesaSampling full_frame() {
  MesaSampling s;
  s.columns = s.image_width = kWidth;
  s.rows = s.image_height = kHeight;
  s.stride_x = s.stride_y = 1;
  s.time = kTime;
  return s;
}

MesaSampling sparse_grid() {
  MesaSampling s = full_frame();
  s.columns = kWidth / kGridStride;
  s.rows = kHeight / kGridStride;
  s.stride_x = s.stride_y = kGridStride;
  return s;
}

class RenderConformance : public testing::TestWithParam<std::string> {};

TEST_P(RenderConformance, RendererAgreesWithMesaAsWellAsSoftpipeDoes) {
  const std::string shader = GetParam();
  const int sine_hash = tools::declares_sine_hash(shader);
  ASSERT_NE(sine_hash, -1) << shader << " lacks the 'Sine-based hash: yes|no' marker";

  CompileResult compiled = compile_file(shader);
  ASSERT_TRUE(compiled.ok()) << "our compiler rejects " << shader << ":\n" << compiled.format_diagnostics();
  SceneSettings scene;
  scene.textures = tools::declared_textures(shader);
  RenderRequest request;
  request.image_width = request.width = kWidth;
  request.image_height = request.height = kHeight;
  request.sigma = 0.0f;  // fragCoord exactly at pixel centres, as gl_FragCoord
  request.time = kTime;
  request.trace = false;
  request.jitter_channels = false;
  std::vector<float> ours = to_mesa_layout(Renderer(*compiled.program, scene).render(request));
  // The same shader as Mesa computes it (docs/MESA_FP.md), held to the same bar.
  CompileOptions mesa_options;
  mesa_options.fp_mode = FpMode::Mesa;
  CompileResult mesa_compiled = compile_file(shader, mesa_options);
  ASSERT_TRUE(mesa_compiled.ok()) << mesa_compiled.format_diagnostics();
  std::vector<float> ours_mesa = to_mesa_layout(Renderer(*mesa_compiled.program, scene).render(request));

  MesaResult llvmpipe =
      tools::run_mesa_render(mesa_render_binary(), shader, "llvmpipe", full_frame(), 0, 0, scene.textures);
  if (llvmpipe.status == MesaResult::Status::NoContext)
    GTEST_SKIP() << "Mesa cannot create an OSMesa GL 3.3 context with llvmpipe here: " << llvmpipe.log;
  ASSERT_EQ(llvmpipe.status, MesaResult::Status::Ok) << "Mesa rejects " << shader << ":\n" << llvmpipe.log;
  // With derivatives softpipe renders a whole window of pixels instead, of as many pixels
  // (at even indices: the image's quads).
  MesaSampling grid = sparse_grid();
  if (tools::takes_derivatives(*compiled.program)) {
    grid.x0 = (kWidth - grid.columns) / 2 & ~1;
    grid.y0 = (kHeight - grid.rows) / 2 & ~1;
    grid.stride_x = grid.stride_y = 1;
  }
  MesaResult softpipe = tools::run_mesa_render(mesa_render_binary(), shader, "softpipe", grid, 0, 0, scene.textures);
  if (softpipe.status == MesaResult::Status::NoContext)
    GTEST_SKIP() << "Mesa cannot create an OSMesa GL 3.3 context with softpipe here: " << softpipe.log;
  ASSERT_EQ(softpipe.status, MesaResult::Status::Ok) << softpipe.log;

  const size_t pixels = size_t(kWidth) * kHeight;
  const double our_share = tools::share_within(ours.data(), llvmpipe.rgba.data(), pixels, kTolerance, 3);
  const std::vector<float> llvmpipe_grid = subsample(llvmpipe.rgba, kWidth, grid);
  const double our_grid_share =
      tools::share_within(subsample(ours, kWidth, grid).data(), llvmpipe_grid.data(), grid.count(), kTolerance, 3);
  const double softpipe_share =
      tools::share_within(softpipe.rgba.data(), llvmpipe_grid.data(), grid.count(), kTolerance, 3);
  const double mesa_share = tools::share_within(ours_mesa.data(), llvmpipe.rgba.data(), pixels, kTolerance, 3);
  const double mesa_grid_share =
      tools::share_within(subsample(ours_mesa, kWidth, grid).data(), llvmpipe_grid.data(), grid.count(), kTolerance, 3);
  const double strict_exact = tools::share_within(ours.data(), llvmpipe.rgba.data(), pixels, 0.0f, 3);
  const double mesa_exact = tools::share_within(ours_mesa.data(), llvmpipe.rgba.data(), pixels, 0.0f, 3);
  std::printf("[render conformance] %-24s sine hash %-3s  within 2e-3 of llvmpipe: ours %.4f (960x640); "
              "ours %.4f, softpipe %.4f (%dx%d grid)\n",
              fs::path(shader).filename().c_str(), sine_hash ? "yes" : "no", our_share, our_grid_share,
              softpipe_share, grid.columns, grid.rows);
  std::printf("[render conformance] %-24s --fp mesa: within 2e-3 %.4f (960x640), %.4f (grid); bit for bit: "
              "strict %.4f, mesa %.4f\n",
              fs::path(shader).filename().c_str(), mesa_share, mesa_grid_share, strict_exact, mesa_exact);
  EXPECT_GE(mesa_grid_share, softpipe_share) << shader << " in mesa mode";
  if (!sine_hash) {
    EXPECT_GE(mesa_share, kBarWithoutSineHash) << shader << " in mesa mode";
  }
  // A shader written to show Mesa's rewrites is held to the bar in mesa mode only (above).
  const bool strict_bar = !tools::shows_mesa_fp(shader);
  if (strict_bar) {
    EXPECT_GE(our_grid_share, softpipe_share)
        << shader << (sine_hash ? ": a sine hash turns 1-ulp differences of sin() into visible ones; softpipe "
                                "uses the C library's sinf, so an executor whose sin differs from it in the "
                                "last bit (even when closer to exact) can fall below softpipe's share"
                              : "");
  }
  if (!sine_hash && strict_bar) {
    EXPECT_GE(our_share, kBarWithoutSineHash) << shader;
  }
}

std::string test_name(const testing::TestParamInfo<std::string>& info) {
  return fs::path(info.param).stem().string();
}

INSTANTIATE_TEST_SUITE_P(Shaders, RenderConformance, testing::ValuesIn(conformance_shaders()), test_name);

}  // namespace
}  // namespace st
