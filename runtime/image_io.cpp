#include "runtime/image_io.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>
#include <zlib.h>

#include <OpenImageIO/imageio.h>

#include "runtime/temp_file.h"

namespace st {

namespace {

// OpenImageIO's messages can run over several lines ("PNG read error: ...\nPNG library error"):
// one line, for an error message that is one line.
std::string one_line(std::string message) {
  while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) message.pop_back();
  for (size_t at; (at = message.find('\n')) != std::string::npos;) message.replace(at, 1, "; ");
  return message;
}

}  // namespace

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
  if (!out) throw std::runtime_error(path + ": cannot write image: " + one_line(OIIO::geterror()));
  OIIO::ImageSpec spec(width, height, channels, OIIO::TypeDesc::UINT8);
  if (color_space) spec.attribute("oiio:ColorSpace", color_space);
  if (!out->open(tmp.string(), spec) || !out->write_image(OIIO::TypeDesc::UINT8, pixels) || !out->close()) {
    const std::string err = one_line(out->geterror());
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

void check_png_chunks(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::error_code ec;
  const uintmax_t size = std::filesystem::file_size(path, ec);
  unsigned char signature[8];
  static const unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (ec || !in.read(reinterpret_cast<char*>(signature), 8) || std::memcmp(signature, kPng, 8) != 0) return;
  const auto be32 = [](const unsigned char* b) {
    return uint32_t(b[0]) << 24 | uint32_t(b[1]) << 16 | uint32_t(b[2]) << 8 | b[3];
  };
  std::vector<unsigned char> buffer(1 << 16);
  // Chunks: u32 big-endian length, 4-byte type, data, CRC-32 of type and data, up to IEND.
  for (uintmax_t pos = 8;;) {
    unsigned char head[8];
    if (!in.read(reinterpret_cast<char*>(head), 8)) return;  // truncated: libpng says so
    const uint32_t length = be32(head);
    const std::string type(reinterpret_cast<const char*>(head + 4), 4);
    if (uintmax_t(length) + 12 > size - pos)
      throw std::runtime_error("cannot read image '" + path + "': a PNG chunk states " + std::to_string(length) +
                               " bytes, the file has " + std::to_string(size - pos - 8) + " left");
    uLong crc = crc32(0L, head + 4, 4);
    for (uint32_t left = length; left > 0;) {
      const uint32_t n = std::min<uint32_t>(left, uint32_t(buffer.size()));
      if (!in.read(reinterpret_cast<char*>(buffer.data()), n)) return;
      crc = crc32(crc, buffer.data(), n);
      left -= n;
    }
    unsigned char stored[4];
    if (!in.read(reinterpret_cast<char*>(stored), 4)) return;
    if (be32(stored) != uint32_t(crc))
      throw std::runtime_error("cannot read image '" + path + "': its PNG chunk '" + type + "' at byte " +
                               std::to_string(pos) + " fails its CRC check (the file is damaged)");
    if (type == "IEND") return;
    pos += uintmax_t(length) + 12;
  }
}

namespace {

// libpng and OpenImageIO print their own lines on stderr about a file they fail to read; the
// exception we throw already holds what they say. Holds what they write meanwhile, and gives
// it back to stderr unless the read failed. Swaps fd 2 for the whole process: only for the
// short reads of setup (textures), where no other thread reports.
class StderrHold {
 public:
  StderrHold() {
    std::fflush(stderr);
    held_ = std::tmpfile();
    saved_ = held_ ? dup(STDERR_FILENO) : -1;
    if (saved_ >= 0) dup2(fileno(held_), STDERR_FILENO);
  }
  StderrHold(const StderrHold&) = delete;
  StderrHold& operator=(const StderrHold&) = delete;
  void drop() { keep_ = false; }
  ~StderrHold() {
    if (saved_ >= 0) {
      std::fflush(stderr);
      dup2(saved_, STDERR_FILENO);
      close(saved_);
      if (keep_) {
        std::rewind(held_);
        char chunk[4096];
        for (size_t n; (n = std::fread(chunk, 1, sizeof chunk, held_)) > 0;) std::fwrite(chunk, 1, n, stderr);
      }
    }
    if (held_) std::fclose(held_);
  }

 private:
  std::FILE* held_ = nullptr;
  int saved_ = -1;
  bool keep_ = true;
};

}  // namespace

Image read_image(const std::string& path, int max_side) {
  check_png_chunks(path);
  StderrHold hold;
  // The reader of the name's extension alone: given the file name, OpenImageIO would sniff the
  // content and hand it to any format that claims it.
  const std::string extension = std::filesystem::path(path).extension().string();
  auto in = extension.size() > 1 ? OIIO::ImageInput::create(extension.substr(1)) : nullptr;
  if (!in) throw std::runtime_error("cannot read image '" + path + "': no image format for its extension");
  OIIO::ImageSpec opened;
  if (!in->open(path, opened)) {
    const std::string message = one_line(in->geterror());
    OIIO::geterror();
    hold.drop();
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
    const std::string message = one_line(in->geterror());
    in->close();
    in->geterror();
    in.reset();  // closing it can leave one more message, global this time
    OIIO::geterror();
    hold.drop();
    throw std::runtime_error("cannot read image '" + path + "': " + message);
  }
  img.planes.resize(interleaved.size());
  for (size_t i = 0; i < n; ++i)
    for (size_t c = 0; c < size_t(img.channels); ++c) img.planes[c * n + i] = interleaved[i * img.channels + c];
  return img;
}

}  // namespace st
