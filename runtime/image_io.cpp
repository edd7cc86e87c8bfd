#include "runtime/image_io.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include <OpenImageIO/imageio.h>

#include "runtime/temp_file.h"

namespace st {

float linear_to_srgb(float x) {
  if (!(x > 0.0f)) return 0.0f;  // also NaN
  if (x >= 1.0f) return 1.0f;
  return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;
}

void write_image_u8(const std::string& path, const uint8_t* pixels, int width, int height, int channels,
                    const char* color_space) {
  const std::filesystem::path target(path);
  const std::filesystem::path tmp = temporary_sibling(target);  // keeps the extension OIIO reads
  auto out = OIIO::ImageOutput::create(tmp.string());
  if (!out) throw std::runtime_error(path + ": cannot write image: " + OIIO::geterror());
  OIIO::ImageSpec spec(width, height, channels, OIIO::TypeDesc::UINT8);
  if (color_space) spec.attribute("oiio:ColorSpace", color_space);
  if (!out->open(tmp.string(), spec) || !out->write_image(OIIO::TypeDesc::UINT8, pixels) || !out->close()) {
    const std::string err = out->geterror();
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error(path + ": cannot write image: " + err);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, target, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error(path + ": cannot write image: " + ec.message());
  }
}

void write_display_png(const std::string& path, const float* rgb, int width, int height) {
  const size_t n = size_t(width) * height;
  std::vector<uint8_t> pixels(n * 3);
  for (size_t i = 0; i < n; ++i)
    for (size_t c = 0; c < 3; ++c) {
      const float v = rgb[c * n + i];
      pixels[i * 3 + c] = v > 0.0f ? uint8_t(std::lround(255.0f * std::min(v, 1.0f))) : 0;  // NaN as 0
    }
  write_image_u8(path, pixels.data(), width, height, 3, "sRGB");
}

void check_png_chunk_sizes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::error_code ec;
  const uintmax_t size = std::filesystem::file_size(path, ec);
  unsigned char signature[8];
  static const unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (ec || !in.read(reinterpret_cast<char*>(signature), 8) || std::memcmp(signature, kPng, 8) != 0) return;
  // Chunks: u32 big-endian length, 4-byte type, data, 4-byte CRC, up to IEND.
  for (uintmax_t pos = 8;;) {
    unsigned char head[8];
    if (!in.read(reinterpret_cast<char*>(head), 8)) return;  // truncated: libpng says so
    pos += 8;
    const uint32_t length = uint32_t(head[0]) << 24 | uint32_t(head[1]) << 16 | uint32_t(head[2]) << 8 | head[3];
    if (uintmax_t(length) + 4 > size - pos)
      throw std::runtime_error("cannot read image '" + path + "': a PNG chunk states " + std::to_string(length) +
                               " bytes, the file has " + std::to_string(size - pos) + " left");
    if (std::memcmp(head + 4, "IEND", 4) == 0) return;
    in.seekg(std::streamoff(length) + 4, std::ios::cur);
    pos += uintmax_t(length) + 4;
  }
}

Image read_image(const std::string& path, int max_side) {
  check_png_chunk_sizes(path);
  // The reader of the name's extension alone: given the file name, OpenImageIO would sniff the
  // content and hand it to any format that claims it.
  const std::string extension = std::filesystem::path(path).extension().string();
  auto in = extension.size() > 1 ? OIIO::ImageInput::create(extension.substr(1)) : nullptr;
  if (!in) throw std::runtime_error("cannot read image '" + path + "': no image format for its extension");
  OIIO::ImageSpec opened;
  if (!in->open(path, opened)) {
    const std::string message = in->geterror();
    OIIO::geterror();
    throw std::runtime_error("cannot read image '" + path + "': " + message);
  }
  const OIIO::ImageSpec& spec = in->spec();
  Image img;
  img.width = spec.width, img.height = spec.height, img.channels = spec.nchannels;
  img.channel_names = spec.channelnames;
  // A header can claim any size: refuse before allocating for it.
  if (img.width <= 0 || img.height <= 0 || img.channels <= 0)
    throw std::runtime_error("cannot read image '" + path + "': it has no pixels");
  constexpr uint64_t kMaxValues = uint64_t(1) << 28;  // 1 GiB of floats
  if (img.width > max_side || img.height > max_side || img.channels > 64 ||
      uint64_t(img.width) * uint64_t(img.height) * uint64_t(img.channels) > kMaxValues)
    throw std::runtime_error("cannot read image '" + path + "': it is " + std::to_string(img.width) + "x" +
                             std::to_string(img.height) + " with " + std::to_string(img.channels) +
                             " channels; at most " + std::to_string(max_side) + " a side, 64 channels and 2^28 "
                             "values are read");
  const size_t n = size_t(img.width) * img.height;
  std::vector<float> interleaved(n * size_t(img.channels));
  if (!in->read_image(0, 0, 0, img.channels, OIIO::TypeDesc::FLOAT, interleaved.data())) {
    // Collect every pending message (OIIO prints those left unread when the reader goes).
    const std::string message = in->geterror();
    in->close();
    in->geterror();
    OIIO::geterror();
    throw std::runtime_error("cannot read image '" + path + "': " + message);
  }
  img.planes.resize(interleaved.size());
  for (size_t i = 0; i < n; ++i)
    for (size_t c = 0; c < size_t(img.channels); ++c) img.planes[c * n + i] = interleaved[i * img.channels + c];
  return img;
}

}  // namespace st
