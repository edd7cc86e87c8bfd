// The whitening statistics reader (WhiteningStats::load). Documented: std::runtime_error
// naming the file.
//
// Input layout: byte 0 is a switch, the rest is the file. With bit 0 of the switch set the
// harness replaces the text's checksum line by a correct one, so that mutations reach the
// parser behind the checksum; with it clear the file is written as it is (the checksum and
// version checks themselves).
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "fuzz/fuzz_input.h"
#include "runtime/whitening.h"

namespace {

std::string with_valid_checksum(std::string text) {
  const size_t at = text.rfind("checksum ");
  if (at != std::string::npos && (at == 0 || text[at - 1] == '\n')) text.resize(at);
  if (!text.empty() && text.back() != '\n') text += '\n';
  char line[40];
  std::snprintf(line, sizeof line, "checksum %016llx\n",
                static_cast<unsigned long long>(
                    st::fuzz::fnv1a(reinterpret_cast<const uint8_t*>(text.data()), text.size())));
  return text + line;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static st::fuzz::ScratchFile file(".txt");
  if (size == 0) return 0;
  std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  if (data[0] & 1) text = with_valid_checksum(std::move(text));
  try {
    const std::string& path = file.write(text);
    const st::WhiteningStats s = st::WhiteningStats::load(path);
    for (size_t c = 0; c < s.size(); ++c) (void)s.apply(c, 0.5f);
    s.require_compatible(s.size(), s.tag, path);
  } catch (const std::runtime_error&) {
  } catch (...) {
    st::fuzz::unexpected_exception("whitening_fuzzer");
  }
  return 0;
}
