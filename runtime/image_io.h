// Plain image files: 8-bit images (PNG previews of display values, or texels stored as they
// are), and a generic reader for any format OpenImageIO knows. PNGs are written, and plain
// 8-bit grey and RGB PNGs read, through libpng; everything else through OpenImageIO, a module
// loaded on first use (runtime/oiio/image_module.h says why).
//
// Colour convention: a shader's fragColor holds display values, already sRGB-encoded, as
// Shadertoy shows them and as the paper's released code saved them (clipped, to 8-bit PNG).
// Renders, references, metrics and previews all keep those values; nothing converts them
// to or from linear light (FLIP alone decodes them, as its definition asks).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace st {

// The sRGB transfer function (IEC 61966-2-1) of a linear value clamped to [0, 1]: for
// pictures drawn in linear colour (plots) before write_display_png.
float linear_to_srgb(float linear);

// Writes 3 channel-major planes (R, G, B, width*height floats each, row 0 at the top) of
// display values as an 8-bit PNG: round(255 clamp(v, 0, 1)), NaN as 0, no transfer curve
// applied (what a GL RGBA8 framebuffer stores for fragColor = v); tagged sRGB, which these
// values are. Atomic: written to a temporary name, then renamed. Throws std::runtime_error
// naming the path on failure.
void write_display_png(const std::string& path, const float* rgb_planes, int width, int height);

// Writes frames of display values (each 3 planes, as write_display_png takes them) as one
// animated image, looping at `fps` frames per second, in the format the name's extension says
// (GIF: OpenImageIO quantises each frame to 256 colours). Atomic; throws std::runtime_error
// naming the path, also for a format that holds no animation.
void write_display_animation(const std::string& path, const std::vector<const float*>& frames, int width, int height,
                             int fps);
// Writes interleaved 8-bit pixels (row 0 at the top) unchanged, in the format the file
// name's extension says (PNG for textures), tagged with color_space when given ("sRGB").
// Atomic; throws std::runtime_error naming the path.
void write_image_u8(const std::string& path, const uint8_t* pixels, int width, int height, int channels,
                    const char* color_space = nullptr);

// An image as channel-major float planes, row 0 at the top, values as OIIO normalises them.
struct Image {
  int width = 0, height = 0, channels = 0;
  std::vector<std::string> channel_names;
  std::vector<float> planes;  // channels planes of width*height
  const float* plane(int c) const { return planes.data() + size_t(c) * width * height; }
};
// Reads the file in the format its name says (OpenImageIO would otherwise try every format
// on a file that fails, and a few bytes can pass for a huge image of another kind). Refuses,
// before allocating, images of more than max_side pixels a side, more than 64 channels or
// more than 2^28 values in all (a header can claim any size).
// Throws std::runtime_error naming the path.
Image read_image(const std::string& path, int max_side = 1 << 16);

// libpng allocates (and zeroes) each chunk's stated length before reading it, so one corrupt
// length costs gigabytes: a PNG whose chunks state more than the file holds is refused here
// first, and so is a chunk that fails its CRC (a damaged file, said in one line rather than in
// libpng's). Files that are not PNG pass. Throws std::runtime_error naming the path.
void check_png_chunks(const std::string& path);

}  // namespace st
