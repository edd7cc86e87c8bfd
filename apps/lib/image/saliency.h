// A classical, non-learned saliency map for tile selection: the spectral residual of Hou &
// Zhang, "Saliency Detection: A Spectral Residual Approach" (CVPR 2007). The paper's MLNet
// needs trained weights that cannot be had here (docs/REPRODUCTION.md §16), so we use this:
//   grey image, box-downsampled so its longer side is `map_size` pixels;
//   F = DFT(grey); L = log |F|; R = L - mean3x3(L) (the "spectral residual");
//   S = |IDFT(exp(R + i arg F))|^2, smoothed by a Gaussian of `blur_sigma` map pixels,
//   scaled to [0, 1].
// It has no learned centre prior, so unlike the paper's MLNet it needs no extended field of
// view around the image.
#pragma once

#include <vector>

#include "apps/lib/image/metrics.h"

namespace st {

struct SaliencyOptions {
  int map_size = 128;       // longer side of the map; Hou & Zhang use 64 (we want finer tiles)
  double blur_sigma = 3.0;  // in map pixels (Hou & Zhang: 8 at their scale)
};

struct SaliencyMap {
  int width = 0, height = 0;
  std::vector<float> values;  // row-major, in [0, 1]
  // Mean over the map cells covering image rectangle [x0, x0+w) x [y0, y0+h) of an image
  // of image_width x image_height pixels.
  double mean_over(int x0, int y0, int w, int h, int image_width, int image_height) const;
};

SaliencyMap spectral_residual_saliency(const RgbView& image, const SaliencyOptions& options = {});

}  // namespace st
