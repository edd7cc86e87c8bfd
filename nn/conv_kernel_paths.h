// SPDX-License-Identifier: MIT
// The two implementations behind conv_kernel.h's dispatching entry points (nn/simd.h picks
// one at run time). Internal to nn: callers use conv_kernel.h.
#pragma once

#include <cstddef>

#include "nn/conv_kernel.h"
#include "nn/conv_kernel_bf16.h"

namespace st::kernel {

constexpr int kPackedBlock = 8;  // output channels per block of pack_weights()

void direct_conv_rows_avx512(const DirectConv& c, int row0, int row1);
void weight_grad_rows_avx512(const WeightGrad& a, int row0, int row1, float* dw);
void leaky_backward_avx512(const float* g, const float* y, float slope, size_t n, float* out);

// No generic twin: without AVX-512 BF16 callers run the fp32 network (bf16_net.h).
void direct_conv_rows_bf16_avx512(const DirectConvBf16& c, int row0, int row1);
void winograd_input_bf16_avx512(const uint32_t* in, size_t in_plane, size_t row_gap, int pairs, int width,
                                uint32_t* v, size_t v_plane, size_t v_stride);
void winograd_output_bf16_avx512(const WinogradOutputBf16& o);

void direct_conv_rows_generic(const DirectConv& c, int row0, int row1);
void weight_grad_rows_generic(const WeightGrad& a, int row0, int row1, float* dw);
void leaky_backward_generic(const float* g, const float* y, float slope, size_t n, float* out);

}  // namespace st::kernel
