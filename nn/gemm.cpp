// SPDX-License-Identifier: MIT
#include "nn/gemm.h"

// GCC 12 reports false "maybe uninitialized" warnings inside Eigen's AVX-512 transposes.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#define EIGEN_DONT_PARALLELIZE
#include <Eigen/Core>

namespace st::gemm {

namespace {
using RowMat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using CMap = Eigen::Map<const RowMat, Eigen::Unaligned, Eigen::OuterStride<>>;
using MMap = Eigen::Map<RowMat, Eigen::Unaligned, Eigen::OuterStride<>>;

CMap as_map(ConstView v) { return CMap(v.data, v.rows, v.cols, Eigen::OuterStride<>(Eigen::Index(v.stride))); }
MMap as_map(View v) { return MMap(v.data, v.rows, v.cols, Eigen::OuterStride<>(Eigen::Index(v.stride))); }
}  // namespace

void multiply(ConstView a, ConstView b, View c, bool accumulate) {
  auto out = as_map(c);
  if (accumulate)
    out.noalias() += as_map(a) * as_map(b);
  else
    out.noalias() = as_map(a) * as_map(b);
}

void multiply_at_b(ConstView a, ConstView b, View c, bool accumulate) {
  auto out = as_map(c);
  if (accumulate)
    out.noalias() += as_map(a).transpose() * as_map(b);
  else
    out.noalias() = as_map(a).transpose() * as_map(b);
}

void multiply_a_bt(ConstView a, ConstView b, View c, bool accumulate) {
  auto out = as_map(c);
  if (accumulate)
    out.noalias() += as_map(a) * as_map(b).transpose();
  else
    out.noalias() = as_map(a) * as_map(b).transpose();
}

}  // namespace st::gemm
