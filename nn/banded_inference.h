// SPDX-License-Identifier: MIT
// DenoiseNet inference fed by bands of input rows (issue 18's fused inference): the leading
// 1x1 layers (1-4) see one pixel at a time, so each band of the input goes through them as it
// is rendered, into the whole image's layer-4 activation, and the input of the whole image
// (a trace of hundreds of channels) is never held at once; finish() runs the rest. The result
// is bit-identical to DenoiseNet::infer (fp32) or Bf16DenoiseNet::infer (bf16) on the whole
// input.
#pragma once

#include <memory>

#include "nn/tensor.h"

namespace st {

class DenoiseNet;

class BandedInference {
 public:
  virtual ~BandedInference() = default;
  /// Rows [row0, row0 + band.h()) of the input, (B, N, rows, W), any order, each row once.
  virtual void add_rows(const Tensor& band, int row0) = 0;
  /// The network's output once every row has been added.
  virtual Tensor finish() = 0;
};

/// fp32: for inputs (n, N, height, width) of `net`; `late` (the whole image's late planes, or
/// null) must outlive the object. `net` must too, unchanged.
std::unique_ptr<BandedInference> banded_inference(DenoiseNet& net, int n, int height, int width,
                                                  const Tensor* late = nullptr);

}  // namespace st
