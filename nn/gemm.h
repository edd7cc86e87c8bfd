// SPDX-License-Identifier: MIT
// Row-major matrix views over raw float buffers and the GEMMs the layers need, on Eigen
// (single-threaded per call: nn/ parallelises above it, in fixed-size tasks).
#pragma once

#include <cstddef>

namespace st::gemm {

/// A rows x cols row-major view; element (r, c) at data[r*stride + c].
struct View {
  float* data;
  int rows, cols;
  size_t stride;
};
struct ConstView {
  const float* data;
  int rows, cols;
  size_t stride;
  ConstView(const float* d, int r, int c, size_t s) : data(d), rows(r), cols(c), stride(s) {}
  ConstView(const View& v) : data(v.data), rows(v.rows), cols(v.cols), stride(v.stride) {}
};

/// c = a * b (accumulate = false) or c += a * b.
void multiply(ConstView a, ConstView b, View c, bool accumulate);
/// c = a^T * b or c += a^T * b  (a is k x m, b is k x n, c is m x n).
void multiply_at_b(ConstView a, ConstView b, View c, bool accumulate);
/// c = a * b^T or c += a * b^T  (a is m x k, b is n x k, c is m x n).
void multiply_a_bt(ConstView a, ConstView b, View c, bool accumulate);

}  // namespace st::gemm
