// Taylor feature importance of the network's input channels (paper §6.1, Equation 1; the
// released implementation's form, docs/REPRODUCTION.md §23): for image k with whitened input z
// and the L2 colour loss L against its reference,
//   Θ_k(l) = | mean over the pixels of z_l of ∂L/∂z_l · z_l |,
// the first-order change of L when channel l is removed (set to 0), and Θ(l) the mean of
// Θ_k(l) over the images. Only the L2 term: the importance asks what the colour error
// depends on, whatever perceptual term the model was trained with.
#pragma once

#include <vector>

#include "nn/model.h"
#include "nn/tensor.h"

namespace st {

struct ImageImportance {
  std::vector<double> signed_scores;  // per input channel: mean over pixels of ∂L/∂z_l · z_l
  double loss = 0;                    // L for this image
};

// z: (1, N, H, W), the whitened input; target: (1, 3, h, w), the network's output size for
// z. The network runs on output tiles of at most `tile` x `tile` pixels, each with the input
// margin it reads, so a full frame needs no more memory than a training batch; the result
// is the whole image's (an input pixel's gradient is the sum of those through every tile that
// reads it, and L is a mean over all output pixels). Adds into the network's parameter
// gradients (the caller may zero them). Throws std::invalid_argument on mismatched shapes.
ImageImportance image_importance(DenoiseNet& net, const Tensor& z, const Tensor& target, int tile = 128);

// Θ over images: add() one image after the other, theta() is the mean of |signed_scores|.
class TaylorImportance {
 public:
  void add(const ImageImportance& image);
  int images() const { return images_; }
  std::vector<double> theta() const;

 private:
  std::vector<double> sum_abs_;
  int images_ = 0;
};

}  // namespace st
