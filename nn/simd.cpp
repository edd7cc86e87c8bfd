// SPDX-License-Identifier: MIT
#include "nn/simd.h"

#include <atomic>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace st::kernel {

namespace {

Isa from_environment() {
  const char* forced = std::getenv("SHADETRACE_SIMD");
  if (forced && std::string(forced) == "generic") return Isa::Generic;
  return cpu_has_avx512() ? Isa::Avx512 : Isa::Generic;
}

std::atomic<int>& chosen() {
  static std::atomic<int> isa{int(from_environment())};
  return isa;
}

}  // namespace

bool cpu_has_avx512() {
#if defined(__x86_64__) || defined(__i386__)
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
         __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq");
#else
  return false;
#endif
}

Isa active_isa() { return Isa(chosen().load(std::memory_order_relaxed)); }

void set_isa(Isa isa) {
  if (isa == Isa::Avx512 && !cpu_has_avx512())
    throw std::invalid_argument("set_isa: this CPU has no AVX-512 (F, VL, BW and DQ are needed)");
  chosen().store(int(isa), std::memory_order_relaxed);
}

const char* isa_name(Isa isa) { return isa == Isa::Avx512 ? "avx512" : "generic"; }

}  // namespace st::kernel
