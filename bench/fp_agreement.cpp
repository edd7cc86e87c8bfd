// bench_fp_agreement: how well each floating-point mode (compiler/fp_mode.h) agrees with Mesa
// on every conformance shader: the share of pixels within the conformance tolerance of Mesa's
// render in R, G and B (tests/tools/conformance_suite.h) and the share equal to it bit for bit,
// for strict and mesa against llvmpipe (the whole 960x640 frame) and softpipe (the 192x128
// grid of every 5th pixel centre, or a window of whole pixels for a shader that takes
// derivatives, as tests/runtime/render_conformance_test.cpp samples it), and softpipe against
// llvmpipe on that grid for scale. compiler/LANGUAGE.md chooses the default mode from this
// table (docs/MESA_FP.md §5).
// Run from the repository root:  build/bench/bench_fp_agreement [--shaders DIR]
#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "compiler/compile.h"
#include "runtime/render.h"
#include "tests/tools/conformance_suite.h"
#include "tests/tools/mesa_oracle.h"

namespace {

namespace fs = std::filesystem;
using st::tools::MesaResult;
using st::tools::MesaSampling;
using st::tools::subsample;
using st::tools::to_mesa_layout;

constexpr int kWidth = 960, kHeight = 640, kGridStride = 5;

MesaSampling full_frame() {
  MesaSampling s;
  s.columns = s.image_width = kWidth;
  s.rows = s.image_height = kHeight;
  s.stride_x = s.stride_y = 1;
  s.time = st::tools::kConformanceTime;
  return s;
}

struct Share {
  double within = 0, exact = 0;
};
Share agreement(const std::vector<float>& a, const std::vector<float>& b, size_t pixels) {
  return {st::tools::share_within(a.data(), b.data(), pixels, st::tools::kConformanceTolerance, 3),
          st::tools::share_within(a.data(), b.data(), pixels, 0.0f, 3)};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Agreement of the strict and mesa floating-point modes with Mesa llvmpipe and softpipe"};
  std::string dir;
  app.add_option("--shaders", dir, "folder of conformance shaders (default: shaders/conformance)");
  CLI11_PARSE(app, argc, argv);
  std::vector<std::string> shaders;
  if (dir.empty()) {
    shaders = st::tools::conformance_shaders();
  } else {
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().extension() == ".glsl") shaders.push_back(e.path().string());
    std::sort(shaders.begin(), shaders.end());
  }
  const std::string mesa = st::tools::mesa_render_binary();
  std::printf("share of pixels within %.0e of Mesa in R, G and B / bit for bit; llvmpipe on the %dx%d frame, "
              "softpipe on its grid\n\n",
              double(st::tools::kConformanceTolerance), kWidth, kHeight);
  std::printf("| shader | strict vs llvmpipe | mesa vs llvmpipe | strict vs softpipe | mesa vs softpipe | "
              "softpipe vs llvmpipe |\n|---|---|---|---|---|---|\n");
  int failures = 0;
  for (const std::string& shader : shaders) {
    const std::array<std::string, 4> textures = st::tools::declared_textures(shader);
    std::vector<float> ours[2];
    bool derivatives = false;
    for (int m = 0; m < 2; ++m) {
      st::CompileOptions options;
      options.fp_mode = m == 0 ? st::FpMode::Strict : st::FpMode::Mesa;
      st::CompileResult compiled = st::compile_file(shader, options);
      if (!compiled.ok()) {
        std::fprintf(stderr, "%s", compiled.format_diagnostics().c_str());
        return 1;
      }
      derivatives = st::tools::takes_derivatives(*compiled.program);
      st::SceneSettings scene;
      scene.textures = textures;
      st::Renderer renderer(*compiled.program, scene);
      st::RenderRequest request;
      request.image_width = request.width = kWidth;
      request.image_height = request.height = kHeight;
      request.sigma = 0.0f;
      request.time = st::tools::kConformanceTime;
      request.trace = false;
      request.jitter_channels = false;
      ours[m] = to_mesa_layout(renderer.render(request));
    }
    MesaSampling grid = full_frame();
    grid.columns = kWidth / kGridStride;
    grid.rows = kHeight / kGridStride;
    grid.stride_x = grid.stride_y = kGridStride;
    if (derivatives) {
      grid.x0 = (kWidth - grid.columns) / 2 & ~1;
      grid.y0 = (kHeight - grid.rows) / 2 & ~1;
      grid.stride_x = grid.stride_y = 1;
    }
    const MesaResult llvmpipe = st::tools::run_mesa_render(mesa, shader, "llvmpipe", full_frame(), 0, 0, textures);
    const MesaResult softpipe = st::tools::run_mesa_render(mesa, shader, "softpipe", grid, 0, 0, textures);
    if (llvmpipe.status != MesaResult::Status::Ok || softpipe.status != MesaResult::Status::Ok) {
      std::fprintf(stderr, "%s: mesa_render failed:\n%s%s\n", shader.c_str(), llvmpipe.log.c_str(), softpipe.log.c_str());
      ++failures;
      continue;
    }
    const size_t frame_pixels = size_t(kWidth) * kHeight;
    const std::vector<float> llvmpipe_grid = subsample(llvmpipe.rgba, kWidth, grid);
    Share s[5] = {agreement(ours[0], llvmpipe.rgba, frame_pixels), agreement(ours[1], llvmpipe.rgba, frame_pixels),
                  agreement(subsample(ours[0], kWidth, grid), softpipe.rgba, grid.count()),
                  agreement(subsample(ours[1], kWidth, grid), softpipe.rgba, grid.count()),
                  agreement(softpipe.rgba, llvmpipe_grid, grid.count())};
    std::printf("| %s |", fs::path(shader).stem().c_str());
    for (const Share& x : s) std::printf(" %.4f / %.4f |", x.within, x.exact);
    std::printf("\n");
    std::fflush(stdout);
  }
  return failures == 0 ? 0 : 1;
}
