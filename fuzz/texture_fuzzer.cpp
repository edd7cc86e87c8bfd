// The image loaders behind textures and reference images: Texture::load (runtime/texture.h,
// with its mip chain) and read_image (runtime/image_io.h), both through OpenImageIO, on a
// file named .png (OIIO picks its reader by the extension and falls back to the others).
// Documented: std::runtime_error naming the file.
//
// Input layout: byte 0 is a switch, the rest is the file. Bit 0 set: the harness recomputes
// every PNG chunk's CRC, so that mutations get past libpng's CRC check to the chunk data.
// Bit 1 set: read_image instead of Texture::load.
#include <array>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "fuzz/fuzz_input.h"
#include "runtime/image_io.h"
#include "runtime/texture.h"

namespace {

uint32_t crc32(const uint8_t* p, size_t n) {
  static const std::array<uint32_t, 256> table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = c & 1 ? 0xedb88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  uint32_t c = 0xffffffffu;
  for (size_t i = 0; i < n; ++i) c = table[(c ^ p[i]) & 0xff] ^ (c >> 8);
  return c ^ 0xffffffffu;
}

uint32_t be32(const uint8_t* p) { return uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3]; }

// Chunks after the 8-byte signature: u32 length, 4-byte type, data, u32 CRC of type + data.
void repair_png_crcs(std::vector<uint8_t>& f) {
  size_t at = 8;
  while (at + 12 <= f.size()) {
    const uint64_t length = be32(&f[at]);
    if (length > f.size() - at - 12) return;
    const uint32_t crc = crc32(&f[at + 4], size_t(length) + 4);
    uint8_t* out = &f[at + 8 + length];
    out[0] = uint8_t(crc >> 24), out[1] = uint8_t(crc >> 16), out[2] = uint8_t(crc >> 8), out[3] = uint8_t(crc);
    at += 12 + length;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static st::fuzz::ScratchFile file(".png");
  if (size == 0) return 0;
  std::vector<uint8_t> bytes(data + 1, data + size);
  if (data[0] & 1) repair_png_crcs(bytes);
  const std::string& path = file.write(bytes.data(), bytes.size());
  try {
    if (data[0] & 2) {
      const st::Image image = st::read_image(path);
      (void)image;
    } else {
      const st::Texture t = st::Texture::load(path);
      (void)t.sample(0, 0.5f, 0.5f, 0.0f);
    }
  } catch (const std::runtime_error&) {
  } catch (...) {
    st::fuzz::unexpected_exception("texture_fuzzer");
  }
  return 0;
}
