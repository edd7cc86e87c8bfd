// Shared by the harnesses: the readers under test take a file path, so each process writes
// its inputs to one temporary file of its own and reuses it, and the checksummed formats get
// a switch that lets the fuzzer past the checksum (see fuzz/README.md, "input layout").
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <string_view>
#include <typeinfo>

namespace st::fuzz {

// One file per process (libFuzzer's -jobs/-fork run several), removed at exit. The extension
// matters to OpenImageIO, which picks its reader by it.
class ScratchFile {
 public:
  explicit ScratchFile(const std::string& extension) {
    const char* dir = std::getenv("TMPDIR");
    path_ = std::string(dir && *dir ? dir : "/tmp") + "/shadetrace-fuzz-" + std::to_string(::getpid()) + extension;
  }
  ~ScratchFile() { std::remove(path_.c_str()); }
  const std::string& write(const uint8_t* data, size_t size) {
    FILE* f = std::fopen(path_.c_str(), "wb");
    if (!f || (size && std::fwrite(data, 1, size, f) != size) || std::fclose(f) != 0) {
      std::perror(path_.c_str());
      std::abort();  // the harness cannot test anything without its file
    }
    return path_;
  }
  const std::string& write(std::string_view bytes) {
    return write(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  }

 private:
  std::string path_;
};

// The FNV-1a the checkpoint and whitening formats use for their checksums.
inline uint64_t fnv1a(const uint8_t* data, size_t size) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (size_t i = 0; i < size; ++i) h = (h ^ data[i]) * 0x100000001b3ull;
  return h;
}

// An exception the API does not document is a bug: print it and abort, so that libFuzzer
// saves the input as a crash.
[[noreturn]] inline void unexpected_exception(const char* harness) {
  try {
    throw;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: undocumented exception %s: %s\n", harness, typeid(e).name(), e.what());
  } catch (...) {
    std::fprintf(stderr, "%s: undocumented exception of a non-std type\n", harness);
  }
  std::abort();
}

}  // namespace st::fuzz
