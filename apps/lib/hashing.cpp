#include "apps/lib/hashing.h"

#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace st {

Fnv1a& Fnv1a::add(std::string_view bytes) {
  for (unsigned char c : bytes) {
    state_ ^= c;
    state_ *= 1099511628211ull;
  }
  return *this;
}

Fnv1a& Fnv1a::add_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot read file");
  char buffer[1 << 16];
  while (in) {
    in.read(buffer, sizeof buffer);
    add(std::string_view(buffer, size_t(in.gcount())));
  }
  return *this;
}

std::string hex64(uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

std::string Fnv1a::hex() const { return hex64(state_); }

}  // namespace st
