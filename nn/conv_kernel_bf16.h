// SPDX-License-Identifier: MIT
// The bf16 direct convolution behind bf16_net.h: bf16 weights and activations, fp32
// accumulation, on CPUs with AVX-512 BF16 (vdpbf16ps multiplies two bf16 pairs and adds both
// products to one fp32 lane, so a vector instruction does twice the multiply-adds of an fp32
// FMA). Same tiling as conv_kernel.h: 8 output channels x up to 48 pixels of one row; the
// reduction runs over input channel pairs and taps in a fixed order, so results do not depend
// on threading.
//
// Activations are "paired": word p * plane + pixel holds channel 2p in its low half and 2p + 1
// in its high half, vdpbf16ps's operand layout. An odd channel count's last high half is zero.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace st::kernel {

/// Whether this CPU runs the bf16 kernels: AVX-512 F/VL/BW/DQ and BF16, and SHADETRACE_SIMD
/// does not force the generic kernels.
bool bf16_available();

/// float -> bf16 as the kernels round: to nearest even, NaN kept (quiet), denormals flushed to
/// a signed zero (vcvtne2ps2bf16 and vdpbf16ps treat denormals as zero).
uint16_t to_bf16(float v);
float from_bf16(uint16_t v);

/// Weights (Cout, Cin, taps) as [Cout/8 blocks][Cin/2 pairs][taps][8] words, each word the
/// bf16 weights of input channels 2p and 2p + 1; zero-padded in both channel counts.
std::vector<uint32_t> pack_weights_bf16(const float* weights, int out_channels, int in_channels, int taps);

inline int channel_pairs(int channels) { return (channels + 1) / 2; }

/// fp32 planes (channels x plane floats) -> paired planes (channel_pairs(channels) x plane words).
void pair_planes(const float* src, int channels, size_t plane, uint32_t* dst);
/// Paired planes -> fp32 planes, the inverse of pair_planes up to the rounding to bf16.
void unpair_planes(const uint32_t* src, int channels, size_t plane, float* dst);

struct DirectConvBf16 {
  // The input: paired bf16 planes, or (1x1 layers only) fp32 planes converted to pairs as each
  // tile is gathered — the network's first layer reads the whitened trace as it is.
  const uint32_t* pairs = nullptr;
  const float* floats = nullptr;
  size_t in_plane = 0;  // words between pair planes, or floats between fp32 planes
  size_t in_row = 0;
  int in_channels = 0;
  const int* taps = nullptr;  // offset of each kernel tap, in pixels, from the output position
  int tap_count = 0;
  const uint32_t* packed = nullptr;  // pack_weights_bf16() result
  int out_channels = 0;
  // The output: paired bf16 planes, or fp32 planes (the network's last layer).
  uint32_t* out_pairs = nullptr;
  float* out_floats = nullptr;
  size_t out_plane = 0, out_row = 0;
  int width = 0;                // output pixels per row
  const float* bias = nullptr;  // out_channels values or null
  bool leaky = false;
  float slope = 0.2f;
  int row_step = 1;  // as DirectConv::row_step
};

/// Computes output rows [row0, row1). Throws std::logic_error where bf16_available() is false.
void direct_conv_rows_bf16(const DirectConvBf16& c, int row0, int row1);

// Winograd F(2,3) down the columns of a 3x3 layer of dilation d (Lavin and Gray, "Fast
// Algorithms for Convolutional Neural Networks", 2016, in one dimension): output rows y and
// y + d come from input rows d_k = y + k d, k = 0..3, as
//   V_0 = d_0 - d_2, V_1 = d_1 + d_2, V_2 = d_2 - d_1, V_3 = d_1 - d_3   (per input channel)
//   M_i = the 1x3 convolution (taps 0, d, 2d along the row) of V_i with U_i
//   row y = M_0 + M_1 + M_2, row y + d = M_1 - M_2 - M_3
// where, per kernel column, U_0 = g_0, U_1 = (g_0 + g_1 + g_2) / 2, U_2 = (g_0 - g_1 + g_2) / 2,
// U_3 = g_2 (g_k the weight of kernel row k). Four 1x3 convolutions of 3 taps make two rows
// where the direct kernel needs 2 x 9 taps: 12 multiply-adds per input channel for 18. The
// V_i are rounded to bf16 as activations are; the M_i stay fp32.

/// The U_i of 3x3 weights (Cout, Cin, 3, 3), each packed as pack_weights_bf16(..., 3).
std::array<std::vector<uint32_t>, 4> pack_winograd_weights_bf16(const float* weights, int out_channels,
                                                                int in_channels);

/// V_0..V_3 of `width` words of each of `pairs` pair planes: input row k at in + k * row_gap;
/// V_i's pair plane p at v + i * v_stride + p * v_plane.
void winograd_input_bf16(const uint32_t* in, size_t in_plane, size_t row_gap, int pairs, int width, uint32_t* v,
                         size_t v_plane, size_t v_stride);

struct WinogradOutputBf16 {
  const float* m = nullptr;  // M_i's channel c at m + i * m_stride + c * m_plane
  size_t m_plane = 0, m_stride = 0;
  int channels = 0, width = 0;
  const float* bias = nullptr;
  bool leaky = false;
  float slope = 0.2f;
  // Row y at out (+ channel planes), row y + d at out + row_gap; only row y when !second_row.
  uint32_t* out_pairs = nullptr;
  float* out_floats = nullptr;
  size_t out_plane = 0, row_gap = 0;
  bool second_row = true;
};
/// The two output rows of one tile row, with bias and activation.
void winograd_output_bf16(const WinogradOutputBf16& o);

}  // namespace st::kernel
