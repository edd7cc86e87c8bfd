#include "runtime/exr_io.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <thread>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <Imath/half.h>

#include "runtime/temp_file.h"

namespace st {

namespace {

constexpr const char* kManifestAttribute = "shadetrace.manifest";
constexpr const char* kAuxAttribute = "shadetrace.aux";
// The colour convention of runtime/image_io.h, said in every file: R, G, B hold display
// values. OpenImageIO reads oiio:ColorSpace back from the header, so tools built on it do
// not take them for linear light (its default for EXR).
constexpr const char* kColourAttribute = "shadetrace.colour";
constexpr const char* kColourConvention =
    "R, G, B are display values (fragColor as Shadertoy shows it: sRGB-encoded, not linear light)";
using half_t = Imath::half;

struct NamedPlane {
  std::string name;
  const float* data;
};

std::vector<NamedPlane> frame_planes(const Frame& f) {
  const size_t n = size_t(f.width) * f.height;
  std::vector<NamedPlane> planes;
  const char* rgb[] = {"R", "G", "B"};
  for (size_t c = 0; c < 3; ++c) planes.push_back({rgb[c], f.color.data() + c * n});
  for (size_t i = 0; i < f.aux_names.size(); ++i) planes.push_back({"aux." + f.aux_names[i], f.aux.data() + i * n});
  const size_t trace_count = n ? f.trace.size() / n : 0;
  for (size_t i = 0; i < trace_count; ++i) planes.push_back({trace_channel_name(i, trace_count), f.trace.data() + i * n});
  if (!f.jitter.empty()) {
    planes.push_back({"jitter.n1", f.jitter.data()});
    planes.push_back({"jitter.n2", f.jitter.data() + n});
  }
  return planes;
}

void check_frame_shape(const std::string& path, const Frame& f, size_t manifest_size) {
  const size_t n = size_t(f.width) * f.height;
  auto bad = [&](const std::string& what) { throw std::runtime_error(path + ": cannot write EXR: " + what); };
  if (f.width <= 0 || f.height <= 0) bad("empty frame");
  if (f.color.size() != 3 * n) bad("colour must be 3 planes");
  if (f.aux.size() != f.aux_names.size() * n) bad("aux planes do not match aux names");
  if (f.trace.size() % n) bad("trace is not a whole number of planes");
  if (manifest_size && manifest_size != f.trace.size() / n) bad("manifest size differs from the trace plane count");
  if (!f.jitter.empty() && f.jitter.size() != 2 * n) bad("jitter must be 2 planes");
}


// OpenEXR trusts each header attribute's stated size and allocates (and zeroes) that much
// before reading it, so one corrupt size costs gigabytes and seconds. Every size is checked
// against what the file holds first. Layout (OpenEXR file format): magic, version, then per
// part the attributes as name\0 type\0 int32 size, value, ended by an empty name; multi-part
// files end with one more empty name.
void check_header_sizes(const std::string& path, const std::function<std::runtime_error(const std::string&)>& bad) {
  constexpr int64_t kMaxSide = 1 << 16;  // as the renderer's largest image
  std::ifstream in(path, std::ios::binary);
  std::error_code ec;
  const uintmax_t file_size = std::filesystem::file_size(path, ec);
  unsigned char start[8];
  if (!in || ec || !in.read(reinterpret_cast<char*>(start), 8)) throw bad("not an OpenEXR file (too short)");
  if (start[0] != 0x76 || start[1] != 0x2f || start[2] != 0x31 || start[3] != 0x01)
    throw bad("not an OpenEXR file (no magic number)");
  const bool multipart = start[5] & 0x10;  // version flag bit 12
  uintmax_t pos = 8;
  auto read_name = [&]() {
    std::string name;
    for (char c; in.get(c) && c != '\0';)
      if (name.size() < 256) name += c;
      else throw bad("header name longer than 255 characters");
    if (!in) throw bad("header truncated");
    pos += name.size() + 1;
    return name;
  };
  for (bool first_part = true;; first_part = false) {
    std::string name = read_name();
    if (name.empty()) {
      if (first_part) throw bad("empty header");
      break;  // the multi-part terminator
    }
    auto read_int32 = [&]() {
      unsigned char b[4];
      if (!in.read(reinterpret_cast<char*>(b), 4)) throw bad("header truncated");
      pos += 4;
      return int32_t(uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24);
    };
    for (; !name.empty(); name = read_name()) {
      const std::string type = read_name();
      const int32_t size = read_int32();
      if (size < 0 || uintmax_t(size) > file_size - pos)
        throw bad("header attribute '" + name + "' claims " + std::to_string(size) + " bytes, the file has " +
                  std::to_string(file_size - pos) + " left");
      if (type == "chlist") {
        // OpenEXR reads a channel list up to its empty name, whatever its stated size: follow it.
        for (std::string channel = read_name(); !channel.empty(); channel = read_name()) {
          in.seekg(16, std::ios::cur);  // pixel type, pLinear + 3 reserved, x and y sampling
          pos += 16;
        }
        continue;
      }
      if (name == "dataWindow" && type == "box2i" && size == 16) {
        // OpenEXR sizes its line buffers from it before reading a pixel.
        const int64_t x0 = read_int32(), y0 = read_int32(), x1 = read_int32(), y1 = read_int32();
        if (x1 < x0 || y1 < y0 || x1 - x0 >= kMaxSide || y1 - y0 >= kMaxSide)
          throw bad("data window " + std::to_string(x0) + "," + std::to_string(y0) + " to " + std::to_string(x1) + "," +
                    std::to_string(y1) + ": at most " + std::to_string(kMaxSide) + " pixels a side");
        continue;
      }
      if (type == "preview" && size >= 8) {
        // Its pixels are allocated from the width and height it states.
        const uint32_t w = uint32_t(read_int32()), h = uint32_t(read_int32());
        if (uint64_t(w) * h * 4 > uint64_t(size) - 8) throw bad("header preview image larger than its attribute");
        in.seekg(size - 8, std::ios::cur);
        pos += uintmax_t(size) - 8;
        continue;
      }
      in.seekg(size, std::ios::cur);
      pos += uintmax_t(size);
    }
    if (!multipart) break;
  }
}

}  // namespace

std::string trace_channel_name(size_t index, size_t count) {
  size_t digits = 1;
  for (size_t v = count > 0 ? count - 1 : 0; v >= 10; v /= 10) ++digits;
  const size_t width = std::max<size_t>(4, digits);
  std::string number = std::to_string(index);
  if (number.size() < width) number.insert(0, width - number.size(), '0');
  return "trace." + number;
}

std::optional<ExrCompression> parse_exr_compression(const std::string& name) {
  static const std::map<std::string, ExrCompression> kNames = {{"none", ExrCompression::None},
                                                                {"rle", ExrCompression::Rle},
                                                                {"zips", ExrCompression::Zips},
                                                                {"zip", ExrCompression::Zip},
                                                                {"piz", ExrCompression::Piz}};
  const auto it = kNames.find(name);
  if (it == kNames.end()) return std::nullopt;
  return it->second;
}

void write_exr(const std::string& path, const Frame& frame, const std::vector<TraceChannel>& manifest, bool half,
               const std::map<std::string, std::string>& attributes, ExrCompression compression) {
  check_frame_shape(path, frame, manifest.size());
  const std::filesystem::path tmp = temporary_sibling(path);
  try {
    Imf::Header header(frame.width, frame.height);
    switch (compression) {
      case ExrCompression::None: header.compression() = Imf::NO_COMPRESSION; break;
      case ExrCompression::Rle: header.compression() = Imf::RLE_COMPRESSION; break;
      case ExrCompression::Zips: header.compression() = Imf::ZIPS_COMPRESSION; break;
      case ExrCompression::Zip: header.compression() = Imf::ZIP_COMPRESSION; break;
      case ExrCompression::Piz: header.compression() = Imf::PIZ_COMPRESSION; break;
    }
    if (!manifest.empty()) header.insert(kManifestAttribute, Imf::StringAttribute(format_manifest(manifest)));
    std::string aux_list;
    for (const std::string& a : frame.aux_names) aux_list += a + "\n";
    header.insert(kAuxAttribute, Imf::StringAttribute(aux_list));
    header.insert(kColourAttribute, Imf::StringAttribute(kColourConvention));
    header.insert("oiio:ColorSpace", Imf::StringAttribute("sRGB"));
    for (const auto& [key, value] : attributes) header.insert(key, Imf::StringAttribute(value));
    const std::vector<NamedPlane> planes = frame_planes(frame);
    for (const NamedPlane& p : planes) header.channels().insert(p.name, Imf::Channel(half ? Imf::HALF : Imf::FLOAT));
    const int threads = int(std::max(1u, std::thread::hardware_concurrency()));
    Imf::OutputFile file(tmp.c_str(), header, threads);
    const size_t w = size_t(frame.width);
    if (!half) {
      // Float slices point straight at the frame's planes: no copy.
      Imf::FrameBuffer buffer;
      for (const NamedPlane& p : planes)
        buffer.insert(p.name, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(const_cast<float*>(p.data)),
                                         sizeof(float), sizeof(float) * w));
      file.setFrameBuffer(buffer);
      file.writePixels(frame.height);
    } else {
      // OpenEXR does not convert float to half on output, so convert a band of rows at a
      // time (memory stays a small fraction of the frame's).
      const int band = 32;
      std::vector<half_t> converted(planes.size() * w * band);
      for (int y0 = 0; y0 < frame.height; y0 += band) {
        const int rows = std::min(band, frame.height - y0);
        Imf::FrameBuffer buffer;
        for (size_t c = 0; c < planes.size(); ++c) {
          half_t* dst = converted.data() + c * w * band;
          const float* src = planes[c].data + size_t(y0) * w;
          for (size_t i = 0; i < size_t(rows) * w; ++i) dst[i] = half_t(src[i]);
          // Slices are addressed by absolute row: shift the base back by y0 rows.
          char* base = reinterpret_cast<char*>(dst) - ptrdiff_t(y0) * ptrdiff_t(w * sizeof(half_t));
          buffer.insert(planes[c].name, Imf::Slice(Imf::HALF, base, sizeof(half_t), sizeof(half_t) * w));
        }
        file.setFrameBuffer(buffer);
        file.writePixels(rows);
      }
    }
  } catch (const std::exception& e) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error(path + ": cannot write EXR: " + e.what());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error(path + ": cannot write EXR: " + ec.message());
  }
}

Frame read_exr(const std::string& path, std::vector<TraceChannel>* manifest_out,
               std::map<std::string, std::string>* attributes_out) {
  auto bad = [&](const std::string& what) -> std::runtime_error {
    return std::runtime_error(path + ": invalid shadetrace EXR: " + what);
  };
  if (!std::filesystem::exists(path)) throw std::runtime_error(path + ": cannot read EXR: no such file");
  check_header_sizes(path, bad);
  try {
    const int threads = int(std::max(1u, std::thread::hardware_concurrency()));
    Imf::InputFile file(path.c_str(), threads);
    const Imf::Header& header = file.header();
    const Imath::Box2i dw = header.dataWindow();
    Frame f;
    f.width = dw.max.x - dw.min.x + 1;
    f.height = dw.max.y - dw.min.y + 1;
    const size_t n = size_t(f.width) * f.height;

    std::vector<std::string> names;
    for (auto it = header.channels().begin(); it != header.channels().end(); ++it) names.emplace_back(it.name());
    auto has = [&](const std::string& c) { return std::find(names.begin(), names.end(), c) != names.end(); };
    for (const char* c : {"R", "G", "B"})
      if (!has(c)) throw bad(std::string("channel ") + c + " missing");

    // Aux planes in the order recorded by the writer; channels not listed go last, sorted.
    std::vector<std::string> aux;
    if (const auto* a = header.findTypedAttribute<Imf::StringAttribute>(kAuxAttribute)) {
      size_t start = 0;
      const std::string& s = a->value();
      while (start < s.size()) {
        size_t end = s.find('\n', start);
        if (end == std::string::npos) end = s.size();
        if (end > start) {
          aux.push_back(s.substr(start, end - start));
          if (!has("aux." + aux.back())) throw bad("aux channel aux." + aux.back() + " listed but missing");
        }
        start = end + 1;
      }
    }
    size_t trace_count = 0;
    bool n1 = false, n2 = false;
    for (const std::string& c : names) {
      if (c.rfind("aux.", 0) == 0 && std::find(aux.begin(), aux.end(), c.substr(4)) == aux.end()) aux.push_back(c.substr(4));
      if (c.rfind("trace.", 0) == 0) ++trace_count;
      n1 |= c == "jitter.n1";
      n2 |= c == "jitter.n2";
    }
    for (size_t i = 0; i < trace_count; ++i)
      if (!has(trace_channel_name(i, trace_count))) throw bad("trace channels are not numbered 0.." + std::to_string(trace_count - 1));
    if (n1 != n2) throw bad("only one of jitter.n1, jitter.n2 present");

    std::vector<TraceChannel> manifest;
    if (const auto* m = header.findTypedAttribute<Imf::StringAttribute>(kManifestAttribute)) {
      manifest = parse_manifest(m->value());
      if (manifest.size() != trace_count)
        throw bad("manifest has " + std::to_string(manifest.size()) + " entries for " + std::to_string(trace_count) +
                  " trace channels");
    }

    f.aux_names = aux;
    f.color.resize(3 * n);
    f.aux.resize(aux.size() * n);
    f.trace.resize(trace_count * n);
    if (n1) f.jitter.resize(2 * n);
    Imf::FrameBuffer buffer;
    const size_t row_bytes = sizeof(float) * size_t(f.width);
    // Slices are addressed from the data window origin, which need not be (0, 0).
    auto insert = [&](const std::string& name, float* plane) {
      char* base = reinterpret_cast<char*>(plane) - (ptrdiff_t(dw.min.y) * ptrdiff_t(row_bytes)) -
                   ptrdiff_t(dw.min.x) * ptrdiff_t(sizeof(float));
      buffer.insert(name, Imf::Slice(Imf::FLOAT, base, sizeof(float), row_bytes));
    };
    const char* rgb[] = {"R", "G", "B"};
    for (size_t c = 0; c < 3; ++c) insert(rgb[c], f.color.data() + c * n);
    for (size_t i = 0; i < aux.size(); ++i) insert("aux." + aux[i], f.aux.data() + i * n);
    for (size_t i = 0; i < trace_count; ++i) insert(trace_channel_name(i, trace_count), f.trace.data() + i * n);
    if (n1) {
      insert("jitter.n1", f.jitter.data());
      insert("jitter.n2", f.jitter.data() + n);
    }
    file.setFrameBuffer(buffer);
    file.readPixels(dw.min.y, dw.max.y);

    if (manifest_out) *manifest_out = std::move(manifest);
    if (attributes_out) {
      attributes_out->clear();
      for (auto it = header.begin(); it != header.end(); ++it)
        if (const auto* s = dynamic_cast<const Imf::StringAttribute*>(&it.attribute()))
          (*attributes_out)[it.name()] = s->value();
    }
    return f;
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    if (what.rfind(path + ":", 0) == 0) throw;
    throw std::runtime_error(path + ": cannot read EXR: " + what);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": cannot read EXR: " + e.what());
  }
}

}  // namespace st
