// Frames as multi-channel OpenEXR files, readable by any EXR tool.
//
// Channels: R G B (colour), aux.<name> (e.g. aux.normal.x, aux.depth), trace.<index>
// (zero-padded to at least 4 digits so that the channel order EXR tools show, which is
// alphabetical, is the trace order), jitter.n1 / jitter.n2. Header attributes (strings):
// shadetrace.manifest (format_manifest of the trace channels), shadetrace.aux (the aux names
// in their Frame order, one per line) and any caller attributes.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "compiler/trace_manifest.h"
#include "runtime/render.h"

namespace st {

// The lossless codecs of OpenEXR that a writer may choose. Their trade-off depends on the
// data (bench_whole_process --trace measures it): ZIP gains most on smooth images
// (references); on trace planes PIZ takes well under ZIP's time, at a size that is larger on
// some shaders and smaller on others; neither gains much on 1-sample colour with its jitter
// planes, which are noise.
enum class ExrCompression { None, Rle, Zips, Zip, Piz };

// "none", "rle", "zips", "zip", "piz"; nullopt for any other name.
std::optional<ExrCompression> parse_exr_compression(const std::string& name);

// The EXR channel name of trace channel `index` out of `count`.
std::string trace_channel_name(size_t index, size_t count);

// Writes atomically (a temporary file beside `path`, then rename): no partial file is ever
// left at `path`. `manifest` must be empty or have one entry per trace plane. `half`
// stores 16-bit channels. Throws std::runtime_error naming the path on failure.
void write_exr(const std::string& path, const Frame& frame, const std::vector<TraceChannel>& manifest, bool half,
               const std::map<std::string, std::string>& attributes = {},
               ExrCompression compression = ExrCompression::Zip);

// Reads a file written by write_exr (any pixel type) and validates it: R, G and B present,
// trace channels numbered 0..N-1 without gaps, manifest (when present) of N entries, jitter
// both or neither. Throws std::runtime_error naming the path on any violation.
Frame read_exr(const std::string& path, std::vector<TraceChannel>* manifest = nullptr,
               std::map<std::string, std::string>* attributes = nullptr);

}  // namespace st
