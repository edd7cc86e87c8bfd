#include "runtime/image_io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <dlfcn.h>
#include <png.h>
#include <unistd.h>
#include <zlib.h>

#include "runtime/oiio/image_module.h"
#include "runtime/temp_file.h"

namespace st {

namespace {

// Where the module lands in the build tree (and in an installation): ../lib beside the
// executable's folder; the path the build gave it otherwise (a test binary elsewhere).
std::string module_path_beside_executable() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return "";
  return (exe.parent_path().parent_path() / "lib" / "libshadetrace_oiio.so").string();
}

bool named_png(const std::string& path) {
  std::string extension = std::filesystem::path(path).extension().string();
  for (char& c : extension) c = char(std::tolower(static_cast<unsigned char>(c)));
  return extension == ".png";
}

const ImageModule& image_module() {
  static const ImageModule* module = [] {
    std::string tried;
    for (const std::string& path : {module_path_beside_executable(), std::string(SHADETRACE_OIIO_MODULE)}) {
      if (path.empty()) continue;
      void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (!handle) {
        tried += std::string(tried.empty() ? "" : "; ") + dlerror();
        continue;
      }
      auto entry = reinterpret_cast<const ImageModule* (*)()>(dlsym(handle, "shadetrace_image_module"));
      const ImageModule* m = entry ? entry() : nullptr;
      if (m && m->abi == kImageModuleAbi) return m;
      tried += std::string(tried.empty() ? "" : "; ") + path + ": not this build's image module";
    }
    throw std::runtime_error("the image module (OpenImageIO) cannot be loaded: " + tried);
  }();
  return *module;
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
  std::string err;
  if (named_png(path) && channels >= 1 && channels <= 4) {
    // libpng's simplified API, without loading OpenImageIO: 8-bit, tagged sRGB (its sRGB
    // chunk) only when asked.
    static const uint32_t kFormats[] = {PNG_FORMAT_GRAY, PNG_FORMAT_GA, PNG_FORMAT_RGB, PNG_FORMAT_RGBA};
    png_image image{};
    image.version = PNG_IMAGE_VERSION;
    image.width = uint32_t(width);
    image.height = uint32_t(height);
    image.format = kFormats[channels - 1];
    if (!color_space || std::string(color_space) != "sRGB") image.flags |= PNG_IMAGE_FLAG_COLORSPACE_NOT_sRGB;
    if (!png_image_write_to_file(&image, tmp.c_str(), 0, pixels, 0, nullptr)) err = image.message;
  } else {
    err = image_module().write_u8(tmp.string(), pixels, width, height, channels, color_space);
  }
  if (!err.empty()) {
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

namespace {

// Planar display values to interleaved 8-bit RGB: round(255 clamp(v, 0, 1)), NaN as 0.
void display_bytes(const float* rgb, size_t n, uint8_t* pixels) {
  for (size_t i = 0; i < n; ++i)
    for (size_t c = 0; c < 3; ++c) {
      const float v = rgb[c * n + i];
      pixels[i * 3 + c] = v > 0.0f ? uint8_t(std::lround(255.0f * std::min(v, 1.0f))) : 0;
    }
}

}  // namespace

void write_display_png(const std::string& path, const float* rgb, int width, int height) {
  const size_t n = size_t(width) * height;
  std::vector<uint8_t> pixels(n * 3);
  display_bytes(rgb, n, pixels.data());
  write_image_u8(path, pixels.data(), width, height, 3, "sRGB");
}

void write_display_animation(const std::string& path, const std::vector<const float*>& frames, int width, int height,
                             int fps) {
  const size_t n = size_t(width) * height;
  std::vector<uint8_t> pixels(n * 3 * frames.size());
  for (size_t f = 0; f < frames.size(); ++f) display_bytes(frames[f], n, pixels.data() + f * n * 3);
  const std::filesystem::path target(path);
  const std::filesystem::path tmp = temporary_sibling(target);
  const std::string err = image_module().write_animation_u8(tmp.string(), pixels.data(), width, height,
                                                            int(frames.size()), fps);
  std::error_code ec;
  if (err.empty()) std::filesystem::rename(tmp, target, ec);
  if (!err.empty() || ec) {
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error(path + ": cannot write animation: " + (err.empty() ? ec.message() : err));
  }
}

namespace {

// What the chunk walk learns of a file that is a PNG: its bit depth, its colour type and
// whether it carries chunks (gamma, chromaticities, an ICC profile, transparency) that
// libpng's simplified API would convert by.
struct PngScan {
  bool is_png = false;
  int bit_depth = 0;
  int colour_type = -1;  // 0 grey, 2 RGB, 3 palette, 4 grey and alpha, 6 RGBA
  bool colour_chunks = false;
};

PngScan scan_png_chunks(const std::string& path) {
  PngScan scan;
  std::ifstream in(path, std::ios::binary);
  std::error_code ec;
  const uintmax_t size = std::filesystem::file_size(path, ec);
  unsigned char signature[8];
  static const unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (ec || !in.read(reinterpret_cast<char*>(signature), 8) || std::memcmp(signature, kPng, 8) != 0) return scan;
  scan.is_png = true;
  const auto be32 = [](const unsigned char* b) {
    return uint32_t(b[0]) << 24 | uint32_t(b[1]) << 16 | uint32_t(b[2]) << 8 | b[3];
  };
  std::vector<unsigned char> buffer(1 << 16);
  // Chunks: u32 big-endian length, 4-byte type, data, CRC-32 of type and data, up to IEND.
  for (uintmax_t pos = 8;;) {
    unsigned char head[8];
    if (!in.read(reinterpret_cast<char*>(head), 8)) return scan;  // truncated: libpng says so
    const uint32_t length = be32(head);
    const std::string type(reinterpret_cast<const char*>(head + 4), 4);
    if (uintmax_t(length) + 12 > size - pos)
      throw std::runtime_error("cannot read image '" + path + "': a PNG chunk states " + std::to_string(length) +
                               " bytes, the file has " + std::to_string(size - pos - 8) + " left");
    if (type == "gAMA" || type == "cHRM" || type == "iCCP" || type == "tRNS") scan.colour_chunks = true;
    uLong crc = crc32(0L, head + 4, 4);
    for (uint32_t left = length; left > 0;) {
      const uint32_t n = std::min<uint32_t>(left, uint32_t(buffer.size()));
      if (!in.read(reinterpret_cast<char*>(buffer.data()), n)) return scan;
      if (type == "IHDR" && left == length && n > 9) scan.bit_depth = buffer[8], scan.colour_type = buffer[9];
      crc = crc32(crc, buffer.data(), n);
      left -= n;
    }
    unsigned char stored[4];
    if (!in.read(reinterpret_cast<char*>(stored), 4)) return scan;
    if (be32(stored) != uint32_t(crc))
      throw std::runtime_error("cannot read image '" + path + "': its PNG chunk '" + type + "' at byte " +
                               std::to_string(pos) + " fails its CRC check (the file is damaged)");
    if (type == "IEND") return scan;
    pos += uintmax_t(length) + 12;
  }
}

}  // namespace

void check_png_chunks(const std::string& path) { scan_png_chunks(path); }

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

namespace {

// An 8-bit grey or RGB PNG without colour-space or transparency chunks through libpng's
// simplified API, which then converts nothing: the values OpenImageIO gives (tested bit for
// bit), without loading it (its start-up). Other PNGs go to OpenImageIO: 16-bit, palettes,
// gamma chunks, and alpha, which OpenImageIO premultiplies on reading and libpng does not.
Image read_plain_png(const std::string& path, int max_side) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  auto fail = [&](const std::string& why) {
    png_image_free(&image);
    return std::runtime_error("cannot read image '" + path + "': " + why);
  };
  if (!png_image_begin_read_from_file(&image, path.c_str())) throw fail(image.message);
  image.format &= ~uint32_t(PNG_FORMAT_FLAG_LINEAR);
  const int channels = int(PNG_IMAGE_SAMPLE_CHANNELS(image.format));
  if (const std::string refusal = image_size_refusal(image.width, image.height, channels, max_side); !refusal.empty())
    throw fail(refusal);
  Image img;
  img.width = int(image.width), img.height = int(image.height), img.channels = channels;
  std::vector<uint8_t> pixels(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, pixels.data(), 0, nullptr)) throw fail(image.message);
  const size_t n = size_t(img.width) * img.height, nc = size_t(img.channels);
  img.planes.resize(n * nc);
  for (size_t i = 0; i < n; ++i)
    for (size_t c = 0; c < nc; ++c) img.planes[c * n + i] = float(pixels[i * nc + c]) * (1.0f / 255.0f);  // as OIIO
  return img;
}

}  // namespace

Image read_image(const std::string& path, int max_side) {
  const PngScan scan = scan_png_chunks(path);
  if (scan.is_png && named_png(path) && scan.bit_depth == 8 && !scan.colour_chunks &&
      (scan.colour_type == 0 || scan.colour_type == 2))
    return read_plain_png(path, max_side);
  const ImageModule& module = image_module();
  StderrHold hold;
  Image img;
  const std::string err = module.read(path, max_side, img);
  if (!err.empty()) {
    hold.drop();
    throw std::runtime_error("cannot read image '" + path + "': " + err);
  }
  return img;
}

}  // namespace st
