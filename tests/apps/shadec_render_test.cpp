// `shadec render` as a user runs it: the built binary on good and bad input. Bad input
// must give one clear line on stderr, a non-zero exit and no file left behind.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>

#include "runtime/exr_io.h"

namespace st {
namespace {

namespace fs = std::filesystem;

const std::string kShadec = std::string(SHADETRACE_BINARY_DIR) + "/apps/shadec";
const std::string kData = std::string(SHADETRACE_SOURCE_DIR) + "/tests/runtime/data/";

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

class ShadecRender : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("shadetrace_shadec_render_" + std::to_string(::getpid()) + "_" +
                                        testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs `shadec render ARGS`, returning the exit status; stderr goes to err_.
  int render(const std::string& args) {
    const std::string cmd = kShadec + " render " + args + " > " + (dir_ / "stdout.txt").string() + " 2> " +
                            (dir_ / "stderr.txt").string();
    const int status = std::system(cmd.c_str());
    err_ = read_text(dir_ / "stderr.txt");
    fs::remove(dir_ / "stdout.txt");
    fs::remove(dir_ / "stderr.txt");
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  std::string out(const std::string& name) const { return (dir_ / name).string(); }
  size_t files_left() const { return size_t(std::distance(fs::directory_iterator(dir_), fs::directory_iterator())); }

  // One line "shadec render: error: ..." mentioning `needle`, and nothing written.
  void expect_clean_failure(const std::string& args, const std::string& needle) {
    SCOPED_TRACE(args);
    EXPECT_NE(render(args), 0);
    EXPECT_NE(err_.find(needle), std::string::npos) << err_;
    EXPECT_EQ(std::count(err_.begin(), err_.end(), '\n'), 1) << err_;
    EXPECT_EQ(files_left(), 0u) << "output left behind";
  }

  fs::path dir_;
  std::string err_;
};

const std::string kGradient = kData + "gradient.glsl";

TEST_F(ShadecRender, WritesColourAuxTraceJitterAndManifest) {
  ASSERT_EQ(render(kGradient + " -o " + out("a.exr") + " --width 32 --height 24 --png " + out("a.png")), 0) << err_;
  std::vector<TraceChannel> manifest;
  const Frame f = read_exr(out("a.exr"), &manifest);
  EXPECT_EQ(f.width, 32);
  EXPECT_EQ(f.height, 24);
  EXPECT_EQ(f.aux_names, (std::vector<std::string>{"normal.x", "normal.y", "normal.z", "depth"}));
  EXPECT_FALSE(f.trace.empty());
  EXPECT_EQ(manifest.size() * 32 * 24, f.trace.size());
  EXPECT_EQ(f.jitter.size(), 2u * 32 * 24);
  EXPECT_TRUE(fs::exists(out("a.png")));
  EXPECT_EQ(files_left(), 2u);
}

TEST_F(ShadecRender, SameSeedSameBytesForAnyThreadCount) {
  const std::string base = kGradient + " --width 40 --height 30 --seed 5";
  ASSERT_EQ(render(base + " --threads 1 -o " + out("a.exr")), 0) << err_;
  ASSERT_EQ(render(base + " --threads 2 -o " + out("b.exr")), 0) << err_;
  ASSERT_EQ(render(kGradient + " --width 40 --height 30 --seed 6 -o " + out("c.exr")), 0) << err_;
  EXPECT_EQ(read_text(out("a.exr")), read_text(out("b.exr")));
  EXPECT_NE(read_text(out("a.exr")), read_text(out("c.exr")));
}

TEST_F(ShadecRender, MultiSampleHalfAndMargin) {
  ASSERT_EQ(render(kGradient + " --width 16 --height 12 --spp 8 --half --margin 4 -o " + out("r.exr")), 0) << err_;
  const Frame f = read_exr(out("r.exr"));
  EXPECT_EQ(f.width, 24);
  EXPECT_EQ(f.height, 20);
  EXPECT_TRUE(f.trace.empty());
  EXPECT_TRUE(f.jitter.empty());
}

TEST_F(ShadecRender, GeometryPlaneReadsTheHitInputs) {
  ASSERT_EQ(render(kData + "plane_uv.glsl --width 24 --height 16 --geometry plane --camera-pos 0,0,5 "
                           "--camera-angles 2.2,0,0.3 --no-trace -o " + out("p.exr")),
            0)
      << err_;
  const Frame f = read_exr(out("p.exr"));
  float max_red = 0;
  for (size_t i = 0; i < 24 * 16; ++i) max_red = std::max(max_red, f.color[i]);
  EXPECT_GT(max_red, 0.0f);  // lit checker squares where the rays hit the plane
}

TEST_F(ShadecRender, TraceStrategyAndTargetReachTheTracePasses) {
  const std::string mandelbrot = std::string(SHADETRACE_SOURCE_DIR) + "/shaders/mandelbrot.glsl --width 12 --height 8";
  ASSERT_EQ(render(mandelbrot + " --trace uniform:20 -o " + out("u.exr")), 0) << err_;
  std::vector<TraceChannel> manifest;
  const Frame f = read_exr(out("u.exr"), &manifest);
  EXPECT_EQ(manifest.size(), 20u);
  EXPECT_EQ(f.trace.size(), 20u * 12 * 8);
  ASSERT_EQ(render(mandelbrot + " --trace full -o " + out("f.exr")), 0) << err_;
  read_exr(out("f.exr"), &manifest);
  EXPECT_GT(manifest.size(), 20u);
}

TEST_F(ShadecRender, TexturesBoundOnTheCommandLine) {
  const std::string shader = kData + "textured.glsl --width 16 --height 12 --no-trace -o " + out("t.exr");
  ASSERT_EQ(render(shader + " --texture iChannel0=" + SHADETRACE_SOURCE_DIR + "/shaders/textures/tiles.png"), 0)
      << err_;
  const Frame f = read_exr(out("t.exr"));
  float sum = 0;
  for (float v : f.color) sum += v;
  EXPECT_GT(sum, 0.0f);
  fs::remove(out("t.exr"));
  expect_clean_failure(shader, "no texture is bound");
  expect_clean_failure(shader + " --texture iChannel7=x.png", "iChannelN=FILE");
}

TEST_F(ShadecRender, BadInputGivesOneLineAndNoOutput) {
  expect_clean_failure(kData + "no_such_shader.glsl -o " + out("x.exr"), "cannot open shader");
  expect_clean_failure(kGradient + " -o " + out("x.exr") + " --geometry cube", "unknown geometry 'cube'");
  expect_clean_failure(kGradient + " -o " + out("x.exr") + " --width 0", "size must be positive");
  expect_clean_failure(kGradient + " -o " + out("x.exr") + " --width 70000 --height 10", "absurd");
  // Fits the side limit, but the trace planes alone would exceed physical memory.
  expect_clean_failure(kGradient + " -o " + out("x.exr") + " --width 65536 --height 65536", "machine has");
  expect_clean_failure(kGradient + " -o " + out("no_dir/x.exr"), "no such directory");
  expect_clean_failure(kGradient + " -o " + out("x.exr") + " --texture iChannel0=" + out("missing.png"),
                       "missing.png");
  expect_clean_failure(kGradient + " -o " + out("x.exr") + " --geometry mesh:" + out("missing.obj"), "missing.obj");
  expect_clean_failure(kGradient + " -o " + out("x.exr") + " --spp 4 --trace uniform", "--trace needs --spp 1");
  expect_clean_failure(kGradient + " -o " + out("x.exr") + " --trace no_such_strategy", "no_such_strategy");
}

TEST_F(ShadecRender, CompileErrorsPrintTheDiagnostics) {
  EXPECT_NE(render(kData + "broken.glsl -o " + out("x.exr")), 0);
  EXPECT_NE(err_.find("broken.glsl:2:"), std::string::npos) << err_;
  EXPECT_NE(err_.find("error:"), std::string::npos) << err_;
  EXPECT_EQ(files_left(), 0u);
}

}  // namespace
}  // namespace st
