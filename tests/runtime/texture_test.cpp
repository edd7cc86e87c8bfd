// Texture sampling: exact texels at centres, bilinear blends, repeat wrap, the v = 0 = bottom
// row convention of files, mip levels for textureLod, and clear errors for missing files.
#include "runtime/texture.h"

#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>

#include <OpenImageIO/imageio.h>
#include <zlib.h>
#include <gtest/gtest.h>

#include "runtime/image_io.h"

namespace st {
namespace {

// 2x2 texture, row 0 at the bottom: r channel holds 1, 2 (bottom) / 3, 4 (top).
Texture four_texels() {
  std::vector<float> rgba;
  for (float v : {1.0f, 2.0f, 3.0f, 4.0f}) rgba.insert(rgba.end(), {v, 10 * v, 0, 1});
  return Texture(2, 2, rgba);
}

TEST(Texture, TexelCentresAreExact) {
  const Texture t = four_texels();
  EXPECT_EQ(t.sample(0, 0.25f, 0.25f, 0), 1.0f);
  EXPECT_EQ(t.sample(0, 0.75f, 0.25f, 0), 2.0f);
  EXPECT_EQ(t.sample(0, 0.25f, 0.75f, 0), 3.0f);
  EXPECT_EQ(t.sample(1, 0.75f, 0.75f, 0), 40.0f);
}

TEST(Texture, BilinearAndRepeatWrap) {
  const Texture t = four_texels();
  EXPECT_FLOAT_EQ(t.sample(0, 0.5f, 0.25f, 0), 1.5f);
  EXPECT_FLOAT_EQ(t.sample(0, 0.5f, 0.5f, 0), 2.5f);
  // At u = 0 the texel left of texel 0 is texel 1 (repeat): (1 + 2) / 2.
  EXPECT_FLOAT_EQ(t.sample(0, 0.0f, 0.25f, 0), 1.5f);
  EXPECT_EQ(t.sample(0, 1.25f, -0.75f, 0), t.sample(0, 0.25f, 0.25f, 0));
  EXPECT_EQ(t.sample(0, -7.75f, 3.75f, 0), t.sample(0, 0.25f, 0.75f, 0));
  EXPECT_EQ(t.sample(0, NAN, 0.5f, 0), 0.0f);
}

TEST(Texture, MipLevelsForTextureLod) {
  const Texture t = four_texels();
  ASSERT_EQ(t.level_count(), 2);
  EXPECT_FLOAT_EQ(t.sample(0, 0.3f, 0.9f, 1), 2.5f);    // 1x1 level: the mean
  EXPECT_FLOAT_EQ(t.sample(0, 0.3f, 0.9f, 7), 2.5f);    // clamped to the last level
  EXPECT_FLOAT_EQ(t.sample(0, 0.25f, 0.25f, 0.5f), 0.5f * (1.0f + 2.5f));
  EXPECT_EQ(t.sample(0, 0.25f, 0.25f, -3), 1.0f);       // clamped to level 0
}

TEST(Texture, LaneSamplingEqualsOneLookupAtATimeBitForBit) {
  // A 37x23 texture (odd sizes, 6 levels) sampled over 1000 lanes: mostly level-0 lookups in
  // and far outside [0, 1] (the 16-lane path), mixed with positive, negative and NaN lods,
  // non-finite and huge coordinates (one lookup at a time); a short tail block.
  std::vector<float> rgba(37 * 23 * 4);
  for (size_t i = 0; i < rgba.size(); ++i) rgba[i] = float((i * 7919) % 1000) / 997.0f;
  const Texture t(37, 23, rgba);
  std::vector<float> u(1003), v(1003), lod(1003);
  uint32_t state = 1;
  auto next = [&] { return (state = state * 1664525u + 1013904223u) >> 8; };
  for (size_t k = 0; k < u.size(); ++k) {
    u[k] = float(int(next() % 200000) - 100000) / 3000.0f;
    v[k] = float(int(next() % 200000) - 100000) / 7000.0f;
    lod[k] = next() % 5 ? 0.0f : float(int(next() % 9) - 3) * 0.7f;
  }
  u[70] = NAN;
  v[200] = INFINITY;
  u[300] = 3e9f;
  lod[400] = NAN;
  v[500] = -1e20f;
  u[600] = 65535.5f;
  // Minified lookups as implicit LODs give them: a block of 16 lanes between the same two
  // levels, the fraction varying and 0 on some lanes (the 16-lane path blends), and blocks
  // clamped at the last level.
  std::vector<float> smooth(u.size());
  for (size_t k = 0; k < u.size(); ++k) smooth[k] = float((k / 16) % 7) + (k % 4 == 0 ? 0.0f : 0.1f * float(k % 8));
  for (int component = 0; component < 4; ++component)
    for (const float* lods : {static_cast<const float*>(nullptr), static_cast<const float*>(lod.data()),
                              static_cast<const float*>(smooth.data())}) {
      std::vector<float> lanes(u.size());
      t.sample_lanes(component, u.data(), v.data(), lods, u.size(), lanes.data());
      for (size_t k = 0; k < u.size(); ++k) {
        const float one = t.sample(component, u[k], v[k], lods ? lods[k] : 0.0f);
        ASSERT_EQ(std::bit_cast<uint32_t>(lanes[k]), std::bit_cast<uint32_t>(one))
            << "lane " << k << " component " << component << (lods ? " with lods" : "");
      }
    }
}

TEST(Texture, TexelFetchReadsExactTexelsAndZeroOutside) {
  const Texture t = four_texels();
  EXPECT_EQ(t.fetch(0, 0, 0, 0), 1.0f);
  EXPECT_EQ(t.fetch(0, 1, 0, 0), 2.0f);
  EXPECT_EQ(t.fetch(1, 0, 1, 0), 30.0f);
  EXPECT_EQ(t.fetch(0, 0, 0, 1), 2.5f);  // the 1x1 level
  // Outside the level, the chain or the components: 0, never a wrapped or clamped texel.
  for (const auto& [x, y, level] : std::vector<std::array<float, 3>>{
           {2, 0, 0}, {-1, 0, 0}, {0, 2, 0}, {1, 0, 1}, {0, 0, 2}, {0, 0, -1}, {NAN, 0, 0}, {3e9f, 0, 0}})
    EXPECT_EQ(t.fetch(0, x, y, level), 0.0f) << x << "," << y << " level " << level;
  EXPECT_EQ(t.fetch(4, 0, 0, 0), 0.0f);
  ImageTextureSampler sampler;
  sampler.set(2, four_texels());
  const float x[] = {1, 0}, y[] = {1, 5}, level[] = {0, 0};
  float out[2], unbound[2];
  sampler.fetch(2, 0, x, y, level, 2, out);
  sampler.fetch(0, 0, x, y, level, 2, unbound);
  EXPECT_EQ(out[0], 4.0f);
  EXPECT_EQ(out[1], 0.0f);
  EXPECT_EQ(unbound[0], 0.0f);
}

TEST(Texture, FileRowsAreFlippedSoVZeroIsTheBottom) {
  const std::string path = (std::filesystem::temp_directory_path() / "shadetrace_texture_test.png").string();
  // 1x2 image: top row red, bottom row blue (file order: top first).
  const unsigned char pixels[] = {255, 0, 0, 0, 0, 255};
  {
    auto out = OIIO::ImageOutput::create(path);
    ASSERT_TRUE(out);
    OIIO::ImageSpec spec(1, 2, 3, OIIO::TypeDesc::UINT8);
    ASSERT_TRUE(out->open(path, spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, pixels));
    out->close();
  }
  ImageTextureSampler sampler({path, "", "", ""});
  std::filesystem::remove(path);
  ASSERT_TRUE(sampler.bound(0));
  EXPECT_FALSE(sampler.bound(1));
  const float u[] = {0.5f, 0.5f}, v[] = {0.25f, 0.75f}, lod[] = {0, 0};
  float red[2], blue[2], alpha[2], unbound[2];
  sampler.sample(0, 0, u, v, lod, 2, red);
  sampler.sample(0, 2, u, v, lod, 2, blue);
  sampler.sample(0, 3, u, v, lod, 2, alpha);
  sampler.sample(1, 0, u, v, lod, 2, unbound);
  EXPECT_EQ(red[0], 0.0f);
  EXPECT_EQ(blue[0], 1.0f);  // v = 0.25: bottom row of the file
  EXPECT_EQ(red[1], 1.0f);
  EXPECT_EQ(alpha[0], 1.0f);
  EXPECT_EQ(unbound[0], 0.0f);
}

// Plain 8-bit PNGs (grey, RGB) are read through libpng, without OpenImageIO (its start-up
// time): the values must be OpenImageIO's bit for bit, for every byte; the layouts with
// alpha still go through OpenImageIO.
TEST(Texture, PlainPngsReadAsOpenImageIOReadsThem) {
  for (int channels = 1; channels <= 4; ++channels) {
    const std::string path = (std::filesystem::temp_directory_path() /
                              ("shadetrace_plain_png_" + std::to_string(channels) + ".png")).string();
    std::vector<unsigned char> pixels(256 * 2 * size_t(channels));
    for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = (unsigned char)((i * 7 + i / 256) % 256);
    {
      auto out = OIIO::ImageOutput::create(path);
      ASSERT_TRUE(out);
      ASSERT_TRUE(out->open(path, OIIO::ImageSpec(256, 2, channels, OIIO::TypeDesc::UINT8)));
      ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, pixels.data()));
      out->close();
    }
    std::vector<float> expected(pixels.size());
    {
      auto in = OIIO::ImageInput::open(path);
      ASSERT_TRUE(in);
      ASSERT_TRUE(in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, expected.data()));
    }
    const Image img = read_image(path);
    std::filesystem::remove(path);
    ASSERT_EQ(img.channels, channels);
    ASSERT_EQ(img.width, 256);
    ASSERT_EQ(img.height, 2);
    const size_t n = 512;
    for (size_t i = 0; i < n; ++i)
      for (size_t c = 0; c < size_t(channels); ++c)
        ASSERT_EQ(std::bit_cast<uint32_t>(img.planes[c * n + i]), std::bit_cast<uint32_t>(expected[i * channels + c]))
            << channels << " channels, pixel " << i << ", channel " << c;
  }
}

TEST(Texture, MissingFileIsAClearError) {
  try {
    ImageTextureSampler sampler({"", "/no/such/texture.png", "", ""});
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("iChannel1"), std::string::npos) << what;
    EXPECT_NE(what.find("/no/such/texture.png"), std::string::npos) << what;
  }
}

// A device or a directory would hang the reader or feed it without end (issue 21).
TEST(Texture, DevicesAndDirectoriesAreRefusedAtOnce) {
  for (const char* path : {"/dev/zero", "/tmp"}) {
    try {
      Texture::load(path);
      FAIL() << "expected an error for " << path;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("must be a regular file"), std::string::npos) << e.what();
    }
  }
}

// Found by fuzz/texture_fuzzer (fuzz/regressions/texture/, a switch byte before the file): a
// PNG chunk stating a huge length made libpng allocate and zero it; a few bytes that are not
// a PNG made OpenImageIO try its other formats until one (WebP) decoded a huge image; a header
// claiming billions of pixels made read_image allocate for them. All are refused at once now.
TEST(Texture, HostilePngNamedFilesAreRefusedAtOnce) {
  const std::filesystem::path dir = std::filesystem::path(SHADETRACE_SOURCE_DIR) / "fuzz/regressions/texture";
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    SCOPED_TRACE(entry.path().string());
    std::ifstream in(entry.path(), std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    const std::string png = (std::filesystem::temp_directory_path() / "shadetrace_chunk_test.png").string();
    std::ofstream(png, std::ios::binary) << bytes.substr(1);
    const auto t0 = std::chrono::steady_clock::now();
    // Both readers the harness drives: the texture loader and the plain image reader.
    for (int reader = 0; reader < 2; ++reader) {
      try {
        if (reader == 0) Texture::load(png);
        else read_image(png);
        FAIL() << "expected an error from reader " << reader;
      } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("cannot read image"), std::string::npos) << e.what();
      }
    }
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
    std::filesystem::remove(png);
  }
}

// A damaged PNG, as a disk or a download leaves it: one line naming the file and what is wrong,
// and nothing of libpng's own on stderr. The first copy fails a chunk's CRC (caught before
// libpng sees it); the second has its CRC made right again, so that libpng's inflate meets the
// damage and the message is theirs, joined into one line.
TEST(Texture, DamagedPngIsOneLineAndNothingOnStderr) {
  std::ifstream in(std::filesystem::path(SHADETRACE_SOURCE_DIR) / "shaders/textures/clouds.png", std::ios::binary);
  const std::string good((std::istreambuf_iterator<char>(in)), {});
  const auto be32 = [&](size_t at) {
    return uint32_t(uint8_t(good[at])) << 24 | uint32_t(uint8_t(good[at + 1])) << 16 |
           uint32_t(uint8_t(good[at + 2])) << 8 | uint8_t(good[at + 3]);
  };
  size_t idat = 8;
  while (good.compare(idat + 4, 4, "IDAT") != 0) idat += 12 + be32(idat);
  const uint32_t length = be32(idat);
  ASSERT_GT(length, 600u);
  for (const bool crc_repaired : {false, true}) {
    SCOPED_TRACE(crc_repaired ? "CRC repaired" : "CRC left wrong");
    std::string bad = good;
    bad.replace(idat + 8 + 500, 4, "\xff\xff\xff\xff");
    if (crc_repaired) {
      const uint32_t crc = uint32_t(crc32(0L, reinterpret_cast<const Bytef*>(bad.data() + idat + 4), length + 4));
      for (int b = 0; b < 4; ++b) bad[idat + 8 + length + b] = char(crc >> (24 - 8 * b));
    }
    const std::string png = (std::filesystem::temp_directory_path() / "shadetrace_damaged_test.png").string();
    std::ofstream(png, std::ios::binary) << bad;
    testing::internal::CaptureStderr();
    std::string what;
    try {
      Texture::load(png);
    } catch (const std::runtime_error& e) {
      what = e.what();
    }
    const std::string printed = testing::internal::GetCapturedStderr();
    EXPECT_NE(what.find("cannot read image '" + png + "'"), std::string::npos) << what;
    EXPECT_NE(what.find(crc_repaired ? "IDAT" : "fails its CRC check"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    EXPECT_EQ(printed, "");
    std::filesystem::remove(png);
  }
}

}  // namespace
}  // namespace st
