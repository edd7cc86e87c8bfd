// SPDX-License-Identifier: MIT
// Losses with value and gradient with respect to the prediction. All are means (over batch,
// channels and pixels), accumulated in double in a fixed order (thread-count independent).
// The training loss of the paper is L = L2 + alpha * L_p; L_p is pluggable (PerceptualLoss),
// SSIM by default because LPIPS weights cannot be obtained here.
#pragma once

#include <memory>
#include <string>

#include "nn/tensor.h"

namespace st {

struct LossResult {
  double value = 0;
  Tensor grad;  // dLoss/dprediction, shape of the prediction
};

/// mean((p - t)^2)
LossResult l2_loss(const Tensor& prediction, const Tensor& target);
/// mean(|p - t|); gradient sign(p - t) (0 where equal)
LossResult l1_loss(const Tensor& prediction, const Tensor& target);

struct SsimOptions {
  int window = 11;           // Gaussian window size (odd)
  double sigma = 1.5;
  double data_range = 1.0;   // L in C1 = (0.01 L)^2, C2 = (0.03 L)^2
};
/// Mean SSIM over channels and the valid window positions (images at least window x window).
double ssim(const Tensor& prediction, const Tensor& target, const SsimOptions& options = {});
/// 1 - mean SSIM, differentiable.
LossResult ssim_loss(const Tensor& prediction, const Tensor& target, const SsimOptions& options = {});

/// Binary cross-entropy on logits against a constant label (0 or 1): mean over all elements of
/// max(z,0) - z*label + log(1 + exp(-|z|)). Gradient (sigmoid(z) - label)/count.
LossResult bce_with_logits(const Tensor& logits, float label);

/// Pluggable perceptual term L_p.
class PerceptualLoss {
 public:
  virtual ~PerceptualLoss() = default;
  virtual std::string name() const = 0;
  virtual LossResult evaluate(const Tensor& prediction, const Tensor& target) const = 0;
};
/// "ssim" -> SSIM loss (default options); throws std::invalid_argument for unknown names.
std::unique_ptr<PerceptualLoss> make_perceptual_loss(const std::string& name);

/// The paper's basic loss L2 + alpha * L_p (alpha = 0.04); L_p may be null (L2 only).
LossResult basic_loss(const Tensor& prediction, const Tensor& target, const PerceptualLoss* perceptual,
                      double alpha = 0.04);

}  // namespace st
