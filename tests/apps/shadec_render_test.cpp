// `shadec render` as a user runs it: the built binary on good and bad input. Bad input
// must give one clear line on stderr, a non-zero exit and no file left behind.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>

#include "runtime/exr_io.h"
#include "runtime/image_io.h"
#include "tests/tools/mesa_oracle.h"
#include "tests/tools/conformance_suite.h"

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

  // One line "shadec render: error: ..." mentioning `needle`, the exit status of its kind
  // (1: the work failed, 2: usage; apps/lib/cli.h), and nothing written.
  void expect_clean_failure(const std::string& args, const std::string& needle, int status) {
    SCOPED_TRACE(args);
    EXPECT_EQ(render(args), status);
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

Imf::Compression stored_codec(const std::string& path) {
  return Imf::InputFile(path.c_str()).header().compression();
}

TEST_F(ShadecRender, CodecIsPizWithATraceNoneWithoutOrAsAsked) {
  const std::string base = kGradient + " --width 16 --height 12";
  ASSERT_EQ(render(base + " -o " + out("t.exr")), 0) << err_;
  EXPECT_EQ(stored_codec(out("t.exr")), Imf::PIZ_COMPRESSION);
  ASSERT_EQ(render(base + " --no-trace -o " + out("n.exr")), 0) << err_;
  EXPECT_EQ(stored_codec(out("n.exr")), Imf::NO_COMPRESSION);
  ASSERT_EQ(render(base + " --compression zip -o " + out("z.exr")), 0) << err_;
  EXPECT_EQ(stored_codec(out("z.exr")), Imf::ZIP_COMPRESSION);
  // The codec changes the bytes, never the values.
  const Frame t = read_exr(out("t.exr")), z = read_exr(out("z.exr"));
  EXPECT_EQ(t.trace, z.trace);
  EXPECT_EQ(t.color, z.color);
  fs::remove_all(dir_);
  fs::create_directories(dir_);
  expect_clean_failure(base + " --compression zip9 -o " + out("x.exr"), "--compression 'zip9'", 2);
}

// OpenImageIO, with the many libraries it loads, costs a process its start-up time; it is
// loaded only for an image that is not a plain 8-bit PNG (runtime/oiio/image_module.h).
TEST_F(ShadecRender, OpenImageIOIsLoadedOnlyForImagesThatAreNotPlainPngs) {
  // The dynamic loader names every library it opens on stderr under LD_DEBUG=files.
  auto libraries_opened = [&](const std::string& args) {
    const std::string log = out("loader.txt");
    const std::string cmd = "LD_DEBUG=files " + kShadec + " render " + args + " --width 8 --height 6 --no-trace" +
                            " > /dev/null 2> " + log;
    EXPECT_EQ(std::system(cmd.c_str()), 0) << read_text(log);
    const std::string text = read_text(log);
    fs::remove(log);
    return text;
  };
  EXPECT_EQ(libraries_opened(kGradient + " -o " + out("a.exr")).find("libOpenImageIO"), std::string::npos);
  EXPECT_EQ(libraries_opened(kGradient + " -o " + out("b.exr") + " --png " + out("b.png")).find("libOpenImageIO"),
            std::string::npos);
  EXPECT_TRUE(fs::exists(out("b.png")));
  // The same texture as TIFF (written here through OpenImageIO) needs it.
  const std::string lookups = std::string(SHADETRACE_SOURCE_DIR) + "/shaders/conformance/texture_lookups.glsl";
  const std::string png = std::string(SHADETRACE_SOURCE_DIR) + "/shaders/textures/tiles.png";
  const std::string table = std::string(SHADETRACE_SOURCE_DIR) + "/shaders/textures/perm256.png";
  const std::string textures = " --texture iChannel1=" + table + " --texture iChannel0=";
  EXPECT_EQ(libraries_opened(lookups + textures + png + " -o " + out("c.exr")).find("libOpenImageIO"),
            std::string::npos);
  const Image tiles = read_image(png);
  std::vector<uint8_t> bytes(tiles.planes.size());
  const size_t n = size_t(tiles.width) * tiles.height;
  for (size_t i = 0; i < n; ++i)
    for (size_t c = 0; c < size_t(tiles.channels); ++c)
      bytes[i * tiles.channels + c] = uint8_t(std::lround(255.0f * tiles.planes[c * n + i]));
  write_image_u8(out("tiles.tif"), bytes.data(), tiles.width, tiles.height, tiles.channels);
  EXPECT_NE(libraries_opened(lookups + textures + out("tiles.tif") + " -o " + out("d.exr")).find("libOpenImageIO"),
            std::string::npos);
  // Both read the same texels.
  EXPECT_EQ(read_exr(out("c.exr")).color, read_exr(out("d.exr")).color);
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
  expect_clean_failure(shader, "no texture is bound", 1);
  expect_clean_failure(shader + " --texture iChannel7=x.png", "iChannelN=FILE", 2);
}

TEST_F(ShadecRender, BadInputGivesOneLineAndNoOutput) {
  expect_clean_failure(kData + "no_such_shader.glsl -o " + out("x.exr"), "cannot open shader", 1);
  expect_clean_failure("/dev/null -o " + out("x.exr"), "not a regular file", 1);
  expect_clean_failure(kGradient + " -o ''", "-o needs a file name", 2);
  expect_clean_failure(kGradient + " -o " + out("x.exr") + " --threads 100000", "--threads must be between", 2);
  expect_clean_failure(kGradient + " -o " + out("x.exr") + " --camera-pos ''", "expected three numbers", 2);
  expect_clean_failure(kGradient + " -o " + out("x.exr") + " --trace full:3", "takes no target", 2);
  expect_clean_failure(kGradient + " -o " + out("x.exr") + " --geometry cube", "unknown geometry 'cube'", 2);
  expect_clean_failure(kGradient + " -o " + out("x.exr") + " --width 0", "size must be positive", 2);
  expect_clean_failure(kGradient + " -o " + out("x.exr") + " --width 70000 --height 10", "absurd", 2);
  // Fits the side limit, but the trace planes alone would exceed physical memory.
  expect_clean_failure(kGradient + " -o " + out("x.exr") + " --width 65536 --height 65536", "machine has", 1);
  expect_clean_failure(kGradient + " -o " + out("no_dir/x.exr"), "no such directory", 1);
  expect_clean_failure(kGradient + " -o " + out("x.exr") + " --texture iChannel0=" + out("missing.png"),
                       "missing.png", 1);
  expect_clean_failure(kGradient + " -o " + out("x.exr") + " --geometry mesh:" + out("missing.obj"), "missing.obj", 1);
  expect_clean_failure(kGradient + " -o " + out("x.exr") + " --spp 4 --trace uniform", "--trace needs --spp 1", 2);
  expect_clean_failure(kGradient + " -o " + out("x.exr") + " --trace no_such_strategy", "no_such_strategy", 2);
  // A usage error: exit 2, CLI11's message (with its "Run with --help" line).
  EXPECT_EQ(render(kGradient + " -o " + out("x.exr") + " --seed -1"), 2);
  EXPECT_NE(err_.find("--seed: must be a non-negative integer"), std::string::npos) << err_;
  EXPECT_EQ(files_left(), 0u);
}

// Issue 21: outputs that would clobber an input or each other, or carry the wrong format
// under their name, are refused before any work; non-finite values are not "unset".
TEST_F(ShadecRender, OutputsNeverOverwriteInputsOrEachOther) {
  const std::string shader = out("s.glsl");
  fs::copy_file(kGradient, shader);
  fs::create_symlink(shader, out("link.exr"));
  const std::string before = read_text(shader);
  auto refused = [&](const std::string& args, const std::string& needle) {
    SCOPED_TRACE(args);
    EXPECT_EQ(render(shader + " --width 8 --height 8 " + args), 2);
    EXPECT_NE(err_.find(needle), std::string::npos) << err_;
    EXPECT_EQ(files_left(), 2u) << "only the shader and the link";
    EXPECT_EQ(read_text(shader), before) << "the shader was overwritten";
  };
  refused("-o " + shader, "name it *.exr");
  refused("-o " + out("link.exr"), "is an input of this command");
  refused("-o " + out("x.exr") + " --png " + out("x.exr"), "name it *.png");
  refused("-o " + out("x.exr") + " --png " + out("link.png") + " --texture iChannel0=" + out("link.png"),
          "is an input of this command");
  refused("-o " + out("x.png"), "name it *.exr");
  refused("-o " + out("x.exr") + " --sigma nan", "--sigma must be");
  refused("-o " + out("x.exr") + " --time inf", "--time must be a finite number");
  refused("-o " + out("x.exr") + " --time 1e400", "--time must be a finite number");
}

TEST_F(ShadecRender, CompileErrorsPrintTheDiagnostics) {
  EXPECT_EQ(render(kData + "broken.glsl -o " + out("x.exr")), 3);
  EXPECT_NE(err_.find("broken.glsl:2:"), std::string::npos) << err_;
  EXPECT_NE(err_.find("error:"), std::string::npos) << err_;
  EXPECT_EQ(files_left(), 0u);
}

// The colour convention of runtime/image_io.h: --png stores fragColor as a GL RGBA8
// framebuffer does, so it matches Mesa's PNG of the same shader (mid-tones included: an
// sRGB curve applied on top would turn 0.5 into 188/255).
TEST_F(ShadecRender, PngPreviewIsWhatMesaDisplays) {
  const std::string shader = out("ramp.glsl");
  std::ofstream(shader) << "void mainImage(out vec4 fragColor, in vec2 fragCoord) {\n"
                           "  vec2 uv = fragCoord / iResolution.xy;\n"
                           "  fragColor = vec4(uv.x, uv.y, 0.25 + 0.5 * uv.x * uv.y, 1.0);\n"
                           "}\n";
  const std::string mesa = tools::mesa_render_binary();
  if (!fs::exists(mesa)) GTEST_SKIP() << "mesa_render not built";
  const std::string mesa_cmd = "GALLIUM_DRIVER=llvmpipe " + tools::shell_quote(mesa) + " " + tools::shell_quote(shader) +
                               " --width 96 --height 64 --stride-x 1 --stride-y 1 --out " + out("mesa.raw") +
                               " --png " + out("mesa.png") + " > /dev/null 2>&1";
  const int mesa_status = std::system(mesa_cmd.c_str());
  if (WIFEXITED(mesa_status) && WEXITSTATUS(mesa_status) == 3) GTEST_SKIP() << "no GL context from Mesa";
  ASSERT_EQ(mesa_status, 0) << mesa_cmd;
  ASSERT_EQ(render(shader + " --no-settings --width 96 --height 64 --sigma 0 --no-trace -o " + out("ours.exr") +
                   " --png " + out("ours.png")),
            0)
      << err_;
  const Image ours = read_image(out("ours.png")), theirs = read_image(out("mesa.png"));
  ASSERT_EQ(ours.width, 96);
  ASSERT_EQ(ours.height, 64);
  ASSERT_EQ(theirs.width, 96);
  ASSERT_EQ(theirs.height, 64);
  size_t equal = 0, mid_tones = 0;
  const size_t n = size_t(96) * 64;
  for (int c = 0; c < 3; ++c)
    for (size_t i = 0; i < n; ++i) {
      const float a = ours.plane(c)[i], b = theirs.plane(c)[i];
      equal += std::abs(a - b) <= 1.0f / 255.0f + 1e-6f;
      mid_tones += a > 0.4f && a < 0.6f;
    }
  EXPECT_EQ(equal, 3 * n) << "texels differing from Mesa's by more than one step";
  EXPECT_GT(mid_tones, n / 10) << "the ramp has mid-tones, where a transfer curve would show";
}

}  // namespace
}  // namespace st
