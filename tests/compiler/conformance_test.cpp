// Conformance of the compiler against a real GLSL implementation: each shader of
// shaders/conformance/ is rendered by Mesa (mesa_render, llvmpipe and softpipe) at a grid
// of pixel centres and evaluated there by our reference interpreter. Mesa's own math is
// approximate, so the bar is calibrated against Mesa itself (issue 2): the share of pixels
// within 2e-3 of llvmpipe in every channel must be at least softpipe's share against
// llvmpipe, and at least 99% on shaders without sine-based hashes.
//
// The MesaRender suite checks the oracle itself (pixel-centre coordinates, the dialect
// wrapper, compile errors) so that a broken oracle cannot pass shaders by accident.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "compiler/compile.h"
#include "tests/tools/conformance_grid.h"
#include "tests/tools/conformance_suite.h"
#include "tests/tools/mesa_oracle.h"

namespace st {
namespace {

namespace fs = std::filesystem;
using tools::MesaResult;
using tools::MesaSampling;

constexpr float kTolerance = tools::kConformanceTolerance;
constexpr double kBarWithoutSineHash = tools::kConformanceBarWithoutSineHash;
using tools::conformance_shaders;
using tools::mesa_render_binary;

class Conformance : public testing::TestWithParam<std::string> {};

TEST_P(Conformance, InterpreterAgreesWithMesaAsWellAsSoftpipeDoes) {
  const std::string shader = GetParam();
  const int sine_hash = tools::declares_sine_hash(shader);
  ASSERT_NE(sine_hash, -1) << shader << " lacks the 'Sine-based hash: yes|no' marker";

  // Our compiler first: its failure is a test failure even where Mesa is unavailable.
  CompileOptions options;
  if (tools::shows_mesa_fp(shader)) options.fp_mode = FpMode::Mesa;
  CompileResult compiled = compile_file(shader, options);
  ASSERT_TRUE(compiled.ok()) << "our compiler rejects " << shader << ":\n" << compiled.format_diagnostics();
  for (const std::string& texture : tools::declared_textures(shader))
    if (!texture.empty())
      GTEST_SKIP() << "reads textures, which this test cannot load (the compiler has no image reader): "
                      "RenderConformance compares it through the renderer";

  const MesaSampling grid = tools::conformance_sampling(*compiled.program);
  MesaResult llvmpipe = tools::run_mesa_render(mesa_render_binary(), shader, "llvmpipe", grid);
  if (llvmpipe.status == MesaResult::Status::NoContext)
    GTEST_SKIP() << "Mesa cannot create an OSMesa GL 3.3 context with llvmpipe here: " << llvmpipe.log;
  ASSERT_EQ(llvmpipe.status, MesaResult::Status::Ok) << "Mesa rejects " << shader << ":\n" << llvmpipe.log;
  MesaResult softpipe = tools::run_mesa_render(mesa_render_binary(), shader, "softpipe", grid);
  if (softpipe.status == MesaResult::Status::NoContext)
    GTEST_SKIP() << "Mesa cannot create an OSMesa GL 3.3 context with softpipe here: " << softpipe.log;
  ASSERT_EQ(softpipe.status, MesaResult::Status::Ok) << softpipe.log;

  std::string unknown_input;
  std::vector<float> ours = tools::interpret_grid(*compiled.program, grid, &unknown_input);
  ASSERT_TRUE(unknown_input.empty()) << "input '" << unknown_input << "' has no value in this test";

  const double our_share = tools::share_within(ours.data(), llvmpipe.rgba.data(), grid.count(), kTolerance);
  const double softpipe_share =
      tools::share_within(softpipe.rgba.data(), llvmpipe.rgba.data(), grid.count(), kTolerance);
  std::printf("[conformance] %-28s sine hash %-3s  within 2e-3 of llvmpipe: ours %.4f  softpipe %.4f  (%zu px)\n",
              fs::path(shader).filename().c_str(), sine_hash ? "yes" : "no", our_share, softpipe_share,
              grid.count());
  EXPECT_GE(our_share, softpipe_share) << shader;
  if (!sine_hash) {
    EXPECT_GE(our_share, kBarWithoutSineHash) << shader;
  }
}

std::string test_name(const testing::TestParamInfo<std::string>& info) {
  return fs::path(info.param).stem().string();
}

INSTANTIATE_TEST_SUITE_P(Shaders, Conformance, testing::ValuesIn(conformance_shaders()), test_name);

TEST(ConformanceSuite, HasAtLeastSixMarkedShaders) {
  std::vector<std::string> shaders = conformance_shaders();
  EXPECT_GE(shaders.size(), 6u);
  for (const std::string& s : shaders) EXPECT_NE(tools::declares_sine_hash(s), -1) << s;
}

// ---- The oracle itself ------------------------------------------------------------------

class MesaRender : public testing::Test {
 protected:
  std::string write_shader(const std::string& name, const std::string& text) {
    fs::path dir = fs::temp_directory_path() / ("shadetrace_conformance_" + std::to_string(getpid()));
    fs::create_directories(dir);
    fs::path path = dir / name;
    std::ofstream(path) << text;
    created_.push_back(path);
    return path.string();
  }
  void TearDown() override {
    for (const fs::path& p : created_) fs::remove(p);
  }
  std::vector<fs::path> created_;
};

// fragCoord must be exactly the pixel centre of the sampled image pixel (y up), and
// iResolution the full image, on both drivers.
TEST_F(MesaRender, SamplesPixelCentresOfTheFullImage) {
  std::string shader = write_shader("coords.glsl",
                                    "void mainImage(out vec4 c, in vec2 f) {\n"
                                    "  c = vec4(f, iResolution.xy);\n"
                                    "}\n");
  MesaSampling s;
  s.columns = 3;
  s.rows = 2;
  s.image_width = 100;
  s.image_height = 50;
  s.x0 = 7;
  s.y0 = 11;
  s.stride_x = 5;
  s.stride_y = 4;
  for (const char* driver : {"llvmpipe", "softpipe"}) {
    MesaResult r = tools::run_mesa_render(mesa_render_binary(), shader, driver, s);
    if (r.status == MesaResult::Status::NoContext) GTEST_SKIP() << "no Mesa context: " << r.log;
    ASSERT_EQ(r.status, MesaResult::Status::Ok) << r.log;
    for (int j = 0; j < s.rows; ++j)
      for (int i = 0; i < s.columns; ++i) {
        const float* px = &r.rgba[(size_t(j) * s.columns + i) * 4];
        EXPECT_EQ(px[0], 7.5f + 5.0f * i) << driver;
        EXPECT_EQ(px[1], 11.5f + 4.0f * j) << driver;
        EXPECT_EQ(px[2], 100.0f);
        EXPECT_EQ(px[3], 50.0f);
      }
  }
}

// Dialect features that plain GLSL would reject: shadetrace pragmas and global `out`
// aux variables (which must act as plain globals, not framebuffer outputs).
TEST_F(MesaRender, AcceptsPragmasAndAuxOutputs) {
  std::string shader = write_shader("dialect.glsl",
                                    "#pragma shadetrace blackbox helper\n"
                                    "out vec3 normal;\n"
                                    "out float depth;\n"
                                    "float helper(float x) { return 2.0 * x; }\n"
                                    "void mainImage(out vec4 c, in vec2 f) {\n"
                                    "  depth = helper(0.25);\n"
                                    "  normal = vec3(0.0, depth, 1.0);\n"
                                    "  float s = 0.0;\n"
                                    "  #pragma shadetrace loop_max 4\n"
                                    "  for (int i = 0; i < int(f.x); i++) s += 1.0;\n"
                                    "  c = vec4(normal, s);\n"
                                    "}\n");
  MesaSampling s;
  s.columns = 3;
  s.rows = 1;
  s.stride_x = 1;
  MesaResult r = tools::run_mesa_render(mesa_render_binary(), shader, "llvmpipe", s);
  if (r.status == MesaResult::Status::NoContext) GTEST_SKIP() << "no Mesa context: " << r.log;
  ASSERT_EQ(r.status, MesaResult::Status::Ok) << r.log;
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(r.rgba[size_t(i) * 4 + 1], 0.5f);
    EXPECT_EQ(r.rgba[size_t(i) * 4 + 3], float(i));  // int(i + 0.5) iterations
  }
}

// A GLSL error fails the render with the GL info log rewritten to file:line:col, pointing
// at the user's line (the wrapper's prelude must not shift line numbers).
TEST_F(MesaRender, CompileErrorNamesFileAndLine) {
  std::string shader = write_shader("broken.glsl",
                                    "void mainImage(out vec4 c, in vec2 f) {\n"
                                    "  c = vec4(1.0);\n"
                                    "  float x = 1;\n"
                                    "}\n");
  MesaSampling s;
  s.columns = s.rows = 1;
  MesaResult r = tools::run_mesa_render(mesa_render_binary(), shader, "llvmpipe", s);
  if (r.status == MesaResult::Status::NoContext) GTEST_SKIP() << "no Mesa context: " << r.log;
  EXPECT_EQ(r.status, MesaResult::Status::Failed);
  EXPECT_NE(r.log.find(shader + ":3:"), std::string::npos) << r.log;
  EXPECT_NE(r.log.find("error"), std::string::npos) << r.log;
}

// Renderer-provided per-pixel inputs have no Mesa equivalent: a clear refusal, not a
// render with zeros.
TEST_F(MesaRender, RefusesPerPixelInputs) {
  std::string shader = write_shader("inputs.glsl",
                                    "/* out float fake; in a comment */\n"
                                    "in vec3 rayDir;\n"
                                    "void mainImage(out vec4 c, in vec2 f) { c = vec4(rayDir, 1.0); }\n");
  MesaSampling s;
  s.columns = s.rows = 1;
  MesaResult r = tools::run_mesa_render(mesa_render_binary(), shader, "llvmpipe", s);
  EXPECT_EQ(r.status, MesaResult::Status::Failed);
  EXPECT_NE(r.log.find("line 2: global 'in' variables"), std::string::npos) << r.log;
}

TEST(MesaOracle, ShareCountsPixelsAgreeingInEveryChannel) {
  const float nan = std::nanf("");
  std::vector<float> a = {0, 0, 0, 1, /**/ 0.5f, 0.5f, 0.5f, 1, /**/ nan, 0, 0, 1, /**/ 1, 1, 1, 1};
  std::vector<float> b = {0, 0, 0.002f, 1, /**/ 0.5f, 0.503f, 0.5f, 1, /**/ nan, 0, 0, 1, /**/ 1, 1, nan, 1};
  EXPECT_DOUBLE_EQ(tools::share_within(a.data(), b.data(), 4, kTolerance), 0.5);
}

}  // namespace
}  // namespace st
