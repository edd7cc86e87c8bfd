// SPDX-License-Identifier: MIT
#include "nn/conv_kernel_bf16.h"

#include <cstring>
#include <stdexcept>

#include "nn/conv_kernel_paths.h"
#include "nn/simd.h"

namespace st::kernel {

bool bf16_available() {
#if defined(__x86_64__) || defined(__i386__)
  static const bool has = cpu_has_avx512() && __builtin_cpu_supports("avx512bf16");
  return has && active_isa() == Isa::Avx512;
#else
  return false;
#endif
}

uint16_t to_bf16(float v) {
  uint32_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  if ((bits & 0x7F800000u) == 0) return uint16_t((bits >> 16) & 0x8000u);  // zero or denormal
  if ((bits & 0x7FFFFFFFu) > 0x7F800000u) return uint16_t((bits >> 16) | 0x0040u);  // NaN, quieted
  bits += 0x7FFFu + ((bits >> 16) & 1u);  // round to nearest, ties to even (may carry to Inf)
  return uint16_t(bits >> 16);
}

float from_bf16(uint16_t v) {
  const uint32_t bits = uint32_t(v) << 16;
  float f;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

std::vector<uint32_t> pack_weights_bf16(const float* weights, int out_channels, int in_channels, int taps) {
  constexpr int kBlock = 8;
  const int blocks = (out_channels + kBlock - 1) / kBlock, pairs = channel_pairs(in_channels);
  std::vector<uint32_t> packed(size_t(blocks) * pairs * taps * kBlock, 0u);
  for (int co = 0; co < out_channels; ++co)
    for (int ci = 0; ci < in_channels; ++ci)
      for (int t = 0; t < taps; ++t) {
        uint32_t& word = packed[((size_t(co / kBlock) * pairs + ci / 2) * taps + t) * kBlock + co % kBlock];
        word |= uint32_t(to_bf16(weights[(size_t(co) * in_channels + ci) * taps + t])) << (16 * (ci % 2));
      }
  return packed;
}

void pair_planes(const float* src, int channels, size_t plane, uint32_t* dst) {
  for (int p = 0; p < channel_pairs(channels); ++p) {
    const float* lo = src + size_t(2 * p) * plane;
    const float* hi = 2 * p + 1 < channels ? lo + plane : nullptr;
    uint32_t* d = dst + size_t(p) * plane;
    for (size_t i = 0; i < plane; ++i) d[i] = to_bf16(lo[i]) | (hi ? uint32_t(to_bf16(hi[i])) << 16 : 0u);
  }
}

void unpair_planes(const uint32_t* src, int channels, size_t plane, float* dst) {
  for (int c = 0; c < channels; ++c) {
    const uint32_t* s = src + size_t(c / 2) * plane;
    float* d = dst + size_t(c) * plane;
    for (size_t i = 0; i < plane; ++i) d[i] = from_bf16(uint16_t(s[i] >> (16 * (c % 2))));
  }
}

void direct_conv_rows_bf16(const DirectConvBf16& c, int row0, int row1) {
  if (!bf16_available()) throw std::logic_error("direct_conv_rows_bf16: this CPU has no AVX-512 BF16");
  if ((c.pairs == nullptr) == (c.floats == nullptr) || (c.out_pairs == nullptr) == (c.out_floats == nullptr))
    throw std::logic_error("direct_conv_rows_bf16: exactly one input and one output are needed");
  if (c.floats && c.tap_count != 1) throw std::logic_error("direct_conv_rows_bf16: fp32 input is for 1x1 layers");
#if defined(__x86_64__) || defined(__i386__)
  direct_conv_rows_bf16_avx512(c, row0, row1);
#endif
}

std::array<std::vector<uint32_t>, 4> pack_winograd_weights_bf16(const float* weights, int out_channels,
                                                                int in_channels) {
  std::array<std::vector<float>, 4> u;
  for (auto& t : u) t.resize(size_t(out_channels) * in_channels * 3);
  for (size_t k = 0; k < size_t(out_channels) * in_channels; ++k)
    for (int x = 0; x < 3; ++x) {
      const float g0 = weights[k * 9 + x], g1 = weights[k * 9 + 3 + x], g2 = weights[k * 9 + 6 + x];
      u[0][k * 3 + x] = g0;
      u[1][k * 3 + x] = 0.5f * (g0 + g1 + g2);
      u[2][k * 3 + x] = 0.5f * (g0 - g1 + g2);
      u[3][k * 3 + x] = g2;
    }
  std::array<std::vector<uint32_t>, 4> packed;
  for (int i = 0; i < 4; ++i) packed[size_t(i)] = pack_weights_bf16(u[size_t(i)].data(), out_channels, in_channels, 3);
  return packed;
}

void winograd_input_bf16(const uint32_t* in, size_t in_plane, size_t row_gap, int pairs, int width, uint32_t* v,
                         size_t v_plane, size_t v_stride) {
  if (!bf16_available()) throw std::logic_error("winograd_input_bf16: this CPU has no AVX-512 BF16");
#if defined(__x86_64__) || defined(__i386__)
  winograd_input_bf16_avx512(in, in_plane, row_gap, pairs, width, v, v_plane, v_stride);
#endif
}

void winograd_output_bf16(const WinogradOutputBf16& o) {
  if (!bf16_available()) throw std::logic_error("winograd_output_bf16: this CPU has no AVX-512 BF16");
  if ((o.out_pairs == nullptr) == (o.out_floats == nullptr))
    throw std::logic_error("winograd_output_bf16: exactly one output is needed");
#if defined(__x86_64__) || defined(__i386__)
  winograd_output_bf16_avx512(o);
#endif
}

}  // namespace st::kernel
