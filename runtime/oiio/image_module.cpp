#include "runtime/oiio/image_module.h"

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>

#include "runtime/image_io.h"

namespace st {
namespace {

// OpenImageIO's messages can run over several lines ("PNG read error: ...\nPNG library error"):
// one line, for an error message that is one line.
std::string one_line(std::string message) {
  while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) message.pop_back();
  for (size_t at; (at = message.find('\n')) != std::string::npos;) message.replace(at, 1, "; ");
  return message.empty() ? "unknown OpenImageIO error" : message;
}

std::string write_u8(const std::string& path, const uint8_t* pixels, int width, int height, int channels,
                     const char* color_space) {
  auto out = OIIO::ImageOutput::create(path);
  if (!out) return one_line(OIIO::geterror());
  OIIO::ImageSpec spec(width, height, channels, OIIO::TypeDesc::UINT8);
  if (color_space) spec.attribute("oiio:ColorSpace", color_space);
  if (!out->open(path, spec) || !out->write_image(OIIO::TypeDesc::UINT8, pixels) || !out->close())
    return one_line(out->geterror());
  return "";
}

std::string read(const std::string& path, int max_side, Image& img) {
  // The reader of the name's extension alone: given the file name, OpenImageIO would sniff the
  // content and hand it to any format that claims it.
  const std::string extension = std::filesystem::path(path).extension().string();
  auto in = extension.size() > 1 ? OIIO::ImageInput::create(extension.substr(1)) : nullptr;
  if (!in) {
    OIIO::geterror();
    return "no image format for its extension";
  }
  OIIO::ImageSpec opened;
  if (!in->open(path, opened)) {
    const std::string message = one_line(in->geterror());
    OIIO::geterror();
    return message;
  }
  const OIIO::ImageSpec& spec = in->spec();
  img.width = spec.width, img.height = spec.height, img.channels = spec.nchannels;
  img.channel_names = spec.channelnames;
  if (std::string refusal = image_size_refusal(img.width, img.height, img.channels, max_side); !refusal.empty())
    return refusal;
  const size_t n = size_t(img.width) * img.height;
  std::vector<float> interleaved(n * size_t(img.channels));
  if (!in->read_image(0, 0, 0, img.channels, OIIO::TypeDesc::FLOAT, interleaved.data())) {
    // Collect every pending message (OIIO prints those left unread when the reader goes).
    const std::string message = one_line(in->geterror());
    in->close();
    in->geterror();
    in.reset();  // closing it can leave one more message, global this time
    OIIO::geterror();
    return message;
  }
  img.planes.resize(interleaved.size());
  for (size_t i = 0; i < n; ++i)
    for (size_t c = 0; c < size_t(img.channels); ++c) img.planes[c * n + i] = interleaved[i * img.channels + c];
  return "";
}

std::string write_animation_u8(const std::string& path, const uint8_t* pixels, int width, int height, int frames,
                               int fps) {
  auto out = OIIO::ImageOutput::create(path);
  if (!out) return one_line(OIIO::geterror());
  if (!out->supports("multiimage") || !out->supports("appendsubimage"))
    return "the " + std::string(out->format_name()) + " format holds no animation";
  OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::UINT8);
  const int rate[2] = {fps, 1};
  spec.attribute("FramesPerSecond", OIIO::TypeRational, rate);
  spec.attribute("gif:LoopCount", 0);  // forever
  const size_t frame_bytes = size_t(width) * height * 3;
  for (int f = 0; f < frames; ++f) {
    const auto mode = f == 0 ? OIIO::ImageOutput::Create : OIIO::ImageOutput::AppendSubimage;
    if (!out->open(path, spec, mode) || !out->write_image(OIIO::TypeDesc::UINT8, pixels + size_t(f) * frame_bytes))
      return one_line(out->geterror());
  }
  if (!out->close()) return one_line(out->geterror());
  return "";
}

const ImageModule kModule = {kImageModuleAbi, write_u8, read, write_animation_u8};

}  // namespace
}  // namespace st

extern "C" const st::ImageModule* shadetrace_image_module() { return &st::kModule; }
