// The per-shader settings JSON (apps/lib/shader_settings.h), through the in-memory entry
// point that load_shader_settings uses after reading the file. Documented: std::runtime_error
// naming the file and the key; anything else (a raw nlohmann exception, std::out_of_range)
// escaping is a bug.
#include <cstdint>
#include <stdexcept>
#include <string_view>

#include "apps/lib/shader_settings.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const st::ShaderSettings s = st::parse_shader_settings(text, "fuzz/settings.json");
    (void)s;
  } catch (const std::runtime_error&) {
  } catch (...) {
    st::fuzz::unexpected_exception("settings_fuzzer");
  }
  return 0;
}
