// Image-quality metrics of the evaluation (docs/REPRODUCTION.md §22): PSNR and SSIM computed
// exactly as scikit-image computes them, on planar RGB images (3 planes of width*height,
// channel-major, the layout of Frame::color). ꟻLIP is in apps/lib/image/flip.h.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace st {

// A planar RGB view: plane c holds pixel (x, y) at data[c*w*h + y*w + x].
struct RgbView {
  std::span<const float> data;
  int width = 0, height = 0;
};

// Clip to [0, 1] and round to 8 bits and back (x -> round(255 clip(x)) / 255), the form in
// which the paper evaluates (it scores 8-bit PNGs).
std::vector<float> quantize_8bit(std::span<const float> planes);

// The mean over all pixels and channels of the squared difference, in double precision.
double mean_squared_error(const RgbView& reference, const RgbView& test);

// 10 log10(range^2 / MSE), MSE over all pixels and channels in double precision
// (skimage.metrics.peak_signal_noise_ratio with data_range=range). +inf when identical.
double psnr(const RgbView& reference, const RgbView& test, double data_range = 1.0);

struct SsimOptions {
  // skimage.metrics.structural_similarity defaults: a 7x7 uniform window (gaussian_weights
  // = False), K1 = 0.01, K2 = 0.03, sample covariance (N / (N - 1)), the mean of the SSIM
  // map after cropping (win_size - 1) / 2 pixels from every side, averaged over channels.
  // That uniform-window variant is the paper's (skimage 0.16 compare_ssim, multichannel).
  // data_range = 1 is what our reports use; the paper's code passed a misspelt keyword and
  // so ran with the float default range 2 (docs/REPRODUCTION.md §22): give 2.0 to match that.
  int window = 7;
  double data_range = 1.0;
  double k1 = 0.01, k2 = 0.03;
};

// Mean SSIM over channels; throws std::invalid_argument when the sizes differ or the image
// is smaller than the window.
double ssim(const RgbView& reference, const RgbView& test, const SsimOptions& options = {});

}  // namespace st
