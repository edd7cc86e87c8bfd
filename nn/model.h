// SPDX-License-Identifier: MIT
// The paper's Figure-3 denoising network as the reference implementation builds it
// (paper §4.1; docs/REPRODUCTION.md §17):
//   1      1x1 conv N -> K, no bias, no activation ("feature reduction")
//   2-4    1x1 conv -> 48, bias, leaky ReLU 0.2
//   5-9    3x3 conv -> 48, dilation 1, 2, 4, 8, 1, bias, leaky ReLU
//   10-12  1x1 conv -> 48, bias, leaky ReLU
//   13     1x1 conv -> 3, bias, no activation
// Input (B, N, H, W) -> output (B, 3, H-32, W-32) with valid padding (receptive radius 16, the
// reference's tile mode: render a 16-pixel margin), or (B, 3, H, W) with same (zero) padding.
//
// The temporal generator of paper Appendix F is this network with `late_channels` more inputs
// that join after the feature reduction: layer 2 reads concat(layer 1's K outputs, the late
// planes), and layers 2-4 start Xavier (docs/REPRODUCTION.md §26). The late planes (previous
// frames' colour) get no gradient: the sequence's frames are trained as separate examples.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "nn/conv2d.h"
#include "nn/layer.h"

namespace st {

enum class InitScheme {
  Identity,  // reference: layer 1 passes colour through, 2-12 identity, 13 Xavier
  Xavier,    // every layer Xavier uniform
};

struct DenoiseNetConfig {
  int input_channels = 200;  // N
  int first_width = 48;      // K (48 for traces; width_for_baseline() for RGBx)
  int width = 48;            // all other hidden layers
  int output_channels = 3;
  Padding padding = Padding::Valid;
  InitScheme init = InitScheme::Identity;
  uint64_t seed = 0;
  /// Input channels the identity init passes to outputs 0..2 of layer 1 (the 1-spp colour).
  std::vector<int> colour_inputs = {0, 1, 2};
  /// Planes concatenated to layer 1's output, before layer 2 (0: the plain network).
  int late_channels = 0;
  /// With late planes, layers 2-4 start Xavier (the released temporal models); false: as
  /// without them (identity from layer 1's outputs, zero from the late planes).
  bool late_layers_xavier = true;
};

class DenoiseNet final : public Module {
 public:
  static constexpr int kReceptiveRadius = 16;  // 1 + 2 + 4 + 8 + 1

  /// Throws std::invalid_argument on a bad config (non-positive sizes, colour index >= N).
  explicit DenoiseNet(const DenoiseNetConfig& config);

  /// Training forward: keeps activations for backward(). x: (B, N, H, W). Consecutive 1x1
  /// layers run fused per pixel run (every output still kept); bit-identical to running
  /// layers().forward(x, true).
  /// late: (B, late_channels, H, W), required exactly when late_channels > 0.
  Tensor forward(const Tensor& x, const Tensor* late = nullptr);
  /// Inference: no activations kept; consecutive 1x1 layers (1-4, 10-13) run fused per pixel
  /// run. Bit-identical to forward().
  Tensor infer(const Tensor& x, const Tensor* late = nullptr);
  /// infer() in two steps: the leading 1x1 layers (1-4, one pixel at a time, so bands of
  /// input rows may go through them apart; banded_inference.h) and layers 5-13.
  /// infer_back(infer_front(x, late)) is infer(x, late).
  Tensor infer_front(const Tensor& x, const Tensor* late = nullptr);
  Tensor infer_back(const Tensor& front);
  /// After forward(): adds dL/dparams for dL/dy = grad_out (shape of forward's output). The
  /// 1x1 runs go backward in one pass per pixel run; bit-identical to layers().backward().
  /// Returns dL/dx (B, N, H, W) when want_input_grad (Taylor feature importance), else empty.
  Tensor backward(const Tensor& grad_out, bool want_input_grad = false);

  /// What a training forward kept for backward(), to set aside while other forwards run (a
  /// temporal step generates three frames before the discriminator gives their gradients).
  struct Activations {
    std::vector<Tensor> layers;
    Tensor reduced;  // layer 1's own output when late planes follow it
  };
  Activations take_activations();
  void restore_activations(Activations activations);

  std::vector<Parameter*> parameters() override { return net_.parameters(); }
  /// "DenoiseNet(N=200,K=48,width=48,out=3,padding=valid)", with ",late=12" before the ")"
  /// when there are late planes — stored in checkpoints.
  std::string describe() const override;
  const DenoiseNetConfig& config() const { return config_; }
  /// Output spatial size for an input of h x w.
  int output_size(int input_size) const;
  /// Multiply-adds of one forward on (B, N, H, W).
  double forward_macs(int b, int h, int w) const;
  /// The 13 layers, for tests and benchmarks.
  Sequential& layers() { return net_; }
  const Sequential& layers() const { return net_; }

  /// Closed-form parameter count of the architecture.
  static size_t parameter_count_for(const DenoiseNetConfig& config);

 private:
  // The late planes joined to layer 1's output h: concat(h, late), after checking late.
  Tensor join_late(const Tensor& h, const Tensor* late) const;

  DenoiseNetConfig config_;
  Sequential net_;
  Tensor reduced_;  // training forward with late planes: layer 1's output
};

/// Reads describe()'s text back (for apps that build the net from a checkpoint); throws
/// std::runtime_error when the text is not a DenoiseNet description.
DenoiseNetConfig parse_denoise_net_description(const std::string& text);

/// RGBx baseline width (docs/REPRODUCTION.md §20): round(48 (N_full + 49) / (M + 49)).
int width_for_baseline(int n_full, int m);

}  // namespace st
