// The frame reader (runtime/exr_io.h read_exr, with the manifest and attributes it returns)
// on arbitrary bytes: OpenEXR's parser, then our validation of channels, aux list and
// manifest. Documented: std::runtime_error naming the path.
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "fuzz/fuzz_input.h"
#include "runtime/exr_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static st::fuzz::ScratchFile file(".exr");
  const std::string& path = file.write(data, size);
  try {
    std::vector<st::TraceChannel> manifest;
    std::map<std::string, std::string> attributes;
    const st::Frame f = st::read_exr(path, &manifest, &attributes);
    (void)f;
  } catch (const std::runtime_error&) {
  } catch (...) {
    st::fuzz::unexpected_exception("exr_fuzzer");
  }
  return 0;
}
