// The part of runtime/image_io that needs OpenImageIO, built as a module of its own
// (libshadetrace_oiio.so) that image_io.cpp loads on first use. Linking OpenImageIO pulls in
// some 250 shared libraries (codecs, GDAL, OpenCV, ...) whose loading and start-up cost every
// process a fixed delay, so a command that writes no PNG and reads no texture (`shadec check`,
// `shadec info`, `shadec render` to EXR) does not link it at all.
//
// The module and the runtime are built together by one compiler from one tree, so the table
// passes C++ types; kImageModuleAbi guards against a stale module from another build.
#pragma once

#include <cstdint>
#include <string>

namespace st {

struct Image;

inline constexpr int kImageModuleAbi = 2;

// Why an image of this size is not read, "" when it is: both readers (OpenImageIO's and
// libpng's) ask before they allocate, since a header can claim any size. At most max_side a
// side, 64 channels and 2^28 values (1 GiB of floats).
inline std::string image_size_refusal(int64_t width, int64_t height, int64_t channels, int max_side) {
  if (width <= 0 || height <= 0 || channels <= 0) return "it has no pixels";
  if (width > max_side || height > max_side || channels > 64 || width * height * channels > (int64_t(1) << 28))
    return "it is " + std::to_string(width) + "x" + std::to_string(height) + " with " + std::to_string(channels) +
           " channels; at most " + std::to_string(max_side) + " a side, 64 channels and 2^28 values are read";
  return "";
}

struct ImageModule {
  int abi;
  // Writes interleaved 8-bit pixels (row 0 at the top) to `path` in the format its extension
  // names, tagged with color_space when not null. Returns "" on success, else the reason.
  std::string (*write_u8)(const std::string& path, const uint8_t* pixels, int width, int height, int channels,
                          const char* color_space);
  // Reads `path` with the reader of its extension alone into `image` (channel-major planes),
  // refusing before it allocates images over max_side a side, 64 channels or 2^28 values.
  // Returns "" on success, else the reason (one line).
  std::string (*read)(const std::string& path, int max_side, Image& image);
  // Writes `frames` images of interleaved 8-bit RGB (each width x height x 3 bytes, one after
  // another) as the subimages of one animated file (GIF) at `fps` frames per second, looping.
  // Returns "" on success, else the reason.
  std::string (*write_animation_u8)(const std::string& path, const uint8_t* pixels, int width, int height, int frames,
                                    int fps);
};

}  // namespace st

// The module's one entry point, looked up by name with dlsym.
extern "C" const st::ImageModule* shadetrace_image_module();
