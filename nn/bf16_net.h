// SPDX-License-Identifier: MIT
// DenoiseNet inference in bf16 (issue 18): the weights and the activations between layers
// rounded to bf16, every sum accumulated in fp32, on CPUs with AVX-512 BF16
// (conv_kernel_bf16.h); chosen 1x1 layers stay fp32. The first layer reads the fp32 input as
// it is and the last writes fp32; consecutive 1x1 layers run fused per run of pixels as in
// DenoiseNet::infer, and the last k x k layer runs fused with the output stage per band of
// rows. Where the CPU lacks BF16, callers use DenoiseNet::infer (fp32): resolve_precision()
// says which.
//
// Not bit-identical to fp32: each bf16 activation keeps 8 significant bits.
// bench_bf16_inference measures how far the outputs of trained models move.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "nn/banded_inference.h"
#include "nn/conv2d.h"
#include "nn/model.h"
#include "nn/tensor.h"

namespace st {

/// "fp32" | "bf16" | "auto" (bf16 where the CPU and the network allow it, else fp32).
enum class Precision { Auto, Fp32, Bf16 };
const char* precision_name(Precision p);
/// Throws std::invalid_argument on anything but the three names.
Precision parse_precision(const std::string& s);

class Bf16DenoiseNet {
 public:
  /// Whether `config` runs in bf16 on this CPU: bf16_available(), and late planes (temporal
  /// models) only after an even first width, so that they start on a pair plane.
  static bool supports(const DenoiseNetConfig& config);
  /// What supports() lacks, in words ("" when it supports the config).
  static std::string unsupported_reason(const DenoiseNetConfig& config);

  /// The layers (0-based) that stay fp32 by default: the last two, when they are 1x1 (12-13 of
  /// the Figure-3 network), and so the output of the layer before them. Each bf16 layer adds
  /// its rounding to the image; these are a small share of the work (docs/ARCHITECTURE.md).
  static std::vector<int> default_fp32_layers(const DenoiseNet& net);

  /// A bf16 copy of `net`'s weights (later changes to `net` are not seen); the 1x1 layers in
  /// `fp32_layers` keep fp32 weights, inputs and outputs. With `winograd`, the 3x3 layers
  /// run as Winograd F(2,3) down the columns (conv_kernel_bf16.h): fewer
  /// multiply-adds, a little more rounding. Throws std::invalid_argument with
  /// unsupported_reason() where !supports(net.config()), and for a k x k layer in fp32_layers.
  explicit Bf16DenoiseNet(const DenoiseNet& net) : Bf16DenoiseNet(net, default_fp32_layers(net)) {}
  Bf16DenoiseNet(const DenoiseNet& net, std::vector<int> fp32_layers, bool winograd = true);

  /// As DenoiseNet::infer, in bf16: x (B, N, H, W) fp32, late as there.
  Tensor infer(const Tensor& x, const Tensor* late = nullptr) const;
  /// infer() fed by bands of input rows (banded_inference.h), for inputs (n, N, height,
  /// width); `late` (or null) and this network must outlive the result.
  std::unique_ptr<BandedInference> banded(int n, int height, int width, const Tensor* late = nullptr) const;

  class Pass;  // one inference's buffers and steps (bf16_net.cpp)

 private:
  struct Layer {
    Conv2dConfig config;
    bool fp32 = false;
    std::vector<uint32_t> packed;     // bf16: kernel::pack_weights_bf16
    std::array<std::vector<uint32_t>, 4> winograd;  // a 3x3 layer's U_i, when it runs as Winograd
    std::vector<float> packed_fp32;   // fp32: kernel::pack_weights
    std::vector<float> bias;          // empty without bias
  };
  // Throws std::invalid_argument where an input of this shape (and the late planes) do not fit.
  void check_input(int n, int c, int h, int w, const Tensor* late) const;

  DenoiseNetConfig config_;
  std::vector<Layer> layers_;
};

/// Chooses the precision `requested` resolves to for `config` on this CPU: Auto is Bf16 where
/// Bf16DenoiseNet::supports(config), else Fp32. Throws std::invalid_argument when Bf16 is
/// requested and not supported (the message says why).
Precision resolve_precision(Precision requested, const DenoiseNetConfig& config);

}  // namespace st
