// Content hashes for cache keys: 64-bit FNV-1a, written as 16 hex digits. Not cryptographic;
// a cache entry also stores its full key text and is rejected when that differs.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace st {

class Fnv1a {
 public:
  Fnv1a& add(std::string_view bytes);
  Fnv1a& add_file(const std::string& path);  // throws std::runtime_error if unreadable
  uint64_t value() const { return state_; }
  std::string hex() const;

 private:
  uint64_t state_ = 14695981039346656037ull;
};

std::string hex64(uint64_t v);

}  // namespace st
