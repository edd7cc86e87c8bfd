// EXR round trips of every channel kind and the manifest; atomic writes; validation.
#include "runtime/exr_io.h"

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>

#include "runtime/image_io.h"

namespace st {
namespace {

namespace fs = std::filesystem;

struct TempDir {
  fs::path path;
  TempDir() : path(fs::temp_directory_path() / ("shadetrace_exr_test_" + std::to_string(::getpid()))) {
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string file(const std::string& name) const { return (path / name).string(); }
  size_t entries() const { return size_t(std::distance(fs::directory_iterator(path), fs::directory_iterator())); }
};

// Distinct, awkward values in every plane: NaN, infinities, denormals, negative zero.
Frame sample_frame(int traces) {
  Frame f;
  f.width = 7;
  f.height = 5;
  const size_t n = 35;
  auto fill = [&](std::vector<float>& v, size_t planes, float base) {
    v.resize(planes * n);
    for (size_t i = 0; i < v.size(); ++i) v[i] = base + 0.37f * float(i) - 3.0f;
  };
  fill(f.color, 3, 0.0f);
  f.color[4] = NAN;
  f.color[5] = -INFINITY;
  f.aux_names = {"normal.x", "normal.y", "normal.z", "depth", "albedo.r"};
  fill(f.aux, f.aux_names.size(), 100.0f);
  f.aux[1] = 1e-40f;
  f.aux[2] = -0.0f;
  fill(f.trace, size_t(traces), -50.0f);
  fill(f.jitter, 2, 7.0f);
  return f;
}

std::vector<TraceChannel> sample_manifest(int traces) {
  std::vector<TraceChannel> m;
  for (int i = 0; i < traces; ++i) {
    TraceChannel c;
    c.index = i;
    c.source = "shader.glsl:" + std::to_string(10 + i) + ":5";
    c.variable = i % 2 ? "col.x" : "";
    c.op = "Mul";
    c.loop = i % 3 - 1;
    c.iteration = i;
    c.loop_class = i % 3 == 1 ? "iterative" : "";
    m.push_back(c);
  }
  return m;
}

void expect_bitwise_equal(const std::vector<float>& a, const std::vector<float>& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(float)));
}

TEST(ExrIo, FloatRoundTripOfEveryChannelAndTheManifest) {
  TempDir dir;
  const int traces = 12;  // more than 10: trace.0010 must sort after trace.0009
  const Frame f = sample_frame(traces);
  const auto manifest = sample_manifest(traces);
  write_exr(dir.file("a.exr"), f, manifest, false, {{"shadetrace.shader", "x.glsl"}});
  EXPECT_EQ(dir.entries(), 1u);  // no temporary left behind
  std::vector<TraceChannel> m2;
  std::map<std::string, std::string> attrs;
  const Frame g = read_exr(dir.file("a.exr"), &m2, &attrs);
  EXPECT_EQ(g.width, 7);
  EXPECT_EQ(g.height, 5);
  EXPECT_EQ(g.aux_names, f.aux_names);  // writer order, not EXR's alphabetical order
  expect_bitwise_equal(g.color, f.color);
  expect_bitwise_equal(g.aux, f.aux);
  expect_bitwise_equal(g.trace, f.trace);
  expect_bitwise_equal(g.jitter, f.jitter);
  ASSERT_EQ(m2.size(), manifest.size());
  for (size_t i = 0; i < m2.size(); ++i) {
    EXPECT_EQ(m2[i].source, manifest[i].source);
    EXPECT_EQ(m2[i].variable, manifest[i].variable);
    EXPECT_EQ(m2[i].loop, manifest[i].loop);
    EXPECT_EQ(m2[i].iteration, manifest[i].iteration);
    EXPECT_EQ(m2[i].loop_class, manifest[i].loop_class);
  }
  EXPECT_EQ(attrs["shadetrace.shader"], "x.glsl");
}

TEST(ExrIo, EveryCodecRoundTripsBitForBitAndNamesItself) {
  TempDir dir;
  const Frame f = sample_frame(4);
  for (const char* name : {"none", "rle", "zips", "zip", "piz"}) {
    const std::optional<ExrCompression> codec = parse_exr_compression(name);
    ASSERT_TRUE(codec) << name;
    const std::string path = dir.file(std::string(name) + ".exr");
    write_exr(path, f, sample_manifest(4), false, {}, *codec);
    const Frame g = read_exr(path);
    expect_bitwise_equal(g.color, f.color);
    expect_bitwise_equal(g.aux, f.aux);
    expect_bitwise_equal(g.trace, f.trace);
    expect_bitwise_equal(g.jitter, f.jitter);
    // The codec is the one asked for (EXR readers see it in the header).
    Imf::InputFile file(path.c_str());
    const char* expected[] = {"none", "rle", "zips", "zip", "piz"};
    const Imf::Compression stored[] = {Imf::NO_COMPRESSION, Imf::RLE_COMPRESSION, Imf::ZIPS_COMPRESSION,
                                       Imf::ZIP_COMPRESSION, Imf::PIZ_COMPRESSION};
    for (int k = 0; k < 5; ++k)
      if (std::string(expected[k]) == name) {
        EXPECT_EQ(file.header().compression(), stored[k]) << name;
      }
  }
  EXPECT_FALSE(parse_exr_compression("zip:9"));
  EXPECT_FALSE(parse_exr_compression("ZIP"));
}

TEST(ExrIo, HalfRoundTripWithinHalfPrecision) {
  TempDir dir;
  const Frame f = sample_frame(3);
  write_exr(dir.file("h.exr"), f, {}, true);
  const Frame g = read_exr(dir.file("h.exr"));
  ASSERT_EQ(g.trace.size(), f.trace.size());
  for (size_t i = 0; i < f.trace.size(); ++i) EXPECT_NEAR(g.trace[i], f.trace[i], std::abs(f.trace[i]) * 1e-3f + 1e-4f);
  EXPECT_TRUE(std::isnan(g.color[4]));
  EXPECT_EQ(g.color[5], -INFINITY);
  write_exr(dir.file("f.exr"), f, {}, false);
  EXPECT_LT(fs::file_size(dir.file("h.exr")), fs::file_size(dir.file("f.exr")));
}

TEST(ExrIo, FrameWithoutTraceOrJitter) {
  TempDir dir;
  Frame f = sample_frame(0);
  f.jitter.clear();
  f.aux_names.clear();
  f.aux.clear();
  write_exr(dir.file("c.exr"), f, {}, false);
  const Frame g = read_exr(dir.file("c.exr"));
  expect_bitwise_equal(g.color, f.color);
  EXPECT_TRUE(g.trace.empty());
  EXPECT_TRUE(g.jitter.empty());
  EXPECT_TRUE(g.aux_names.empty());
}

TEST(ExrIo, TraceChannelNamesSortInTraceOrder) {
  EXPECT_EQ(trace_channel_name(7, 12), "trace.0007");
  EXPECT_EQ(trace_channel_name(12345, 20000), "trace.12345");
  EXPECT_EQ(trace_channel_name(5, 20000), "trace.00005");
  EXPECT_LT(trace_channel_name(9, 10), trace_channel_name(10, 11));
}

TEST(ExrIo, UnwritablePathThrowsAndLeavesNothing) {
  TempDir dir;
  EXPECT_THROW(write_exr(dir.file("no_dir/x.exr"), sample_frame(1), {}, false), std::runtime_error);
  EXPECT_EQ(dir.entries(), 0u);
  Frame bad = sample_frame(2);
  bad.color.pop_back();
  EXPECT_THROW(write_exr(dir.file("bad.exr"), bad, {}, false), std::runtime_error);
  EXPECT_THROW(write_exr(dir.file("bad.exr"), sample_frame(2), sample_manifest(3), false), std::runtime_error);
  EXPECT_EQ(dir.entries(), 0u);
}

TEST(ExrIo, ReaderRejectsNonExrAndMissingFiles) {
  TempDir dir;
  std::ofstream(dir.file("junk.exr")) << "not an exr file";
  try {
    read_exr(dir.file("junk.exr"));
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("junk.exr"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_exr(dir.file("missing.exr")), std::runtime_error);
}

// A killed writer leaves its temporary; the next write of the same target removes it when
// its process is gone, and leaves those of running processes alone (issue 21).
TEST(ExrIo, StaleTemporariesOfDeadWritersAreRemoved) {
  TempDir dir;
  const std::string dead = dir.file(".f.exr.tmp999999999.exr");  // above any pid_max
  const std::string alive = dir.file(".f.exr.tmp1.exr");          // init runs
  const std::string other = dir.file(".g.exr.tmp999999999.exr");  // another target
  for (const std::string& p : {dead, alive, other}) std::ofstream(p) << "partial";
  Frame f;
  f.width = f.height = 1;
  f.color = {0.1f, 0.2f, 0.3f};
  write_exr(dir.file("f.exr"), f, {}, false);
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(alive));
  EXPECT_TRUE(fs::exists(other));
  EXPECT_TRUE(fs::exists(dir.file("f.exr")));
}

// Found by fuzz/exr_fuzzer (fuzz/regressions/exr/): a header attribute claiming a huge size
// (directly, or after a channel list OpenEXR reads past its stated size), or a huge data
// window, made OpenEXR allocate and zero gigabytes before anything failed. Now a clear
// error, before OpenEXR reads the file.
TEST(ExrIo, HeaderAttributesLargerThanTheFileAreRefusedAtOnce) {
  const fs::path dir = fs::path(SHADETRACE_SOURCE_DIR) / "fuzz/regressions/exr";
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    SCOPED_TRACE(entry.path().string());
    ++files;
    const auto t0 = std::chrono::steady_clock::now();
    try {
      read_exr(entry.path().string());
      FAIL() << "expected an error";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("invalid shadetrace EXR: "), std::string::npos) << e.what();
    }
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0.5);
  }
  EXPECT_GE(files, 3);
}

TEST(ImageIo, DisplayPngStoresTheValuesAsTheyAre) {
  TempDir dir;
  // 2x1: display grey 0.5 (stored 128, not the 188 of encoding it again as if it were
  // linear) and a NaN/over-range pixel clamped to black/white.
  const float rgb[] = {0.5f, NAN, 0.5f, 2.0f, 0.5f, -1.0f};
  write_display_png(dir.file("p.png"), rgb, 2, 1);
  EXPECT_EQ(dir.entries(), 1u);
  const Image img = read_image(dir.file("p.png"));
  ASSERT_EQ(img.width, 2);
  ASSERT_EQ(img.channels, 3);
  EXPECT_NEAR(img.plane(0)[0], 128.0f / 255.0f, 1e-6f);
  EXPECT_EQ(img.plane(0)[1], 0.0f);
  EXPECT_EQ(img.plane(1)[1], 1.0f);
  EXPECT_EQ(img.plane(2)[1], 0.0f);
  EXPECT_THROW(write_display_png(dir.file("no_dir/p.png"), rgb, 2, 1), std::runtime_error);
  EXPECT_THROW(read_image(dir.file("missing.png")), std::runtime_error);
}

}  // namespace
}  // namespace st
