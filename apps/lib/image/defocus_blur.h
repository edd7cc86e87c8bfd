// Defocus blur, one of the targets of learned post-processing (the paper §5.3): a network
// learns to turn a noisy 1-sample render into this filtered image. It follows the paper's
// released implementation:
//   blur stack: the image and its OpenCV Gaussian blurs of kernel sizes 3, 5, 9, 17, 33 with
//     sigma 0, i.e. the sigma OpenCV derives from the size, 0.3((k - 1)/2 - 1) + 0.8, giving
//     sigma levels 0, 0.8, 1.1, 1.7, 2.9, 5.3 (and, for sizes 3 and 5, OpenCV's binomial
//     tables in place of the sampled Gaussian: opencv_default_kernel);
//   depth: ray distance t per pixel, misses set to the farthest hit, smoothed by a bilateral
//     filter (OpenCV bilateralFilter with d = 0, sigmaColor = sigmaSpace = 15), normalised to
//     [0, 1] by its own min and max; d' = max(1.2 d - 0.2, 0) and sigma = 5.3 d' (near sharp);
//   output: per pixel, linear interpolation in sigma between the two stack levels that bracket
//     that pixel's sigma.
// Images are planar float (plane c holds pixel (x, y) at c*w*h + y*w + x); borders are
// OpenCV's BORDER_REFLECT_101 (... 2 1 | 0 1 2 ... |), folded again when a window is wider
// than the image.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "apps/lib/image/metrics.h"

namespace st {

// Kernel sizes of the blur stack, finest first.
inline constexpr std::array<int, 5> kDefocusKernelSizes = {3, 5, 9, 17, 33};

// OpenCV's sigma for a Gaussian given only its (odd) size: 0.3((ksize - 1)/2 - 1) + 0.8.
double opencv_gaussian_sigma(int ksize);

// Sigma of each blur-stack level: 0 (the image itself), then opencv_gaussian_sigma of each
// kernel size. The last one (5.3) is the sigma of the farthest depth.
std::array<double, 6> defocus_stack_sigmas();

// The ksize taps of exp(-x^2 / (2 sigma^2)), x = -(ksize-1)/2 .. (ksize-1)/2, divided by their
// sum (in double, then rounded to float). Throws std::invalid_argument unless ksize is odd and
// positive and sigma is positive and finite.
std::vector<float> gaussian_kernel(int ksize, double sigma);

// The kernel OpenCV's GaussianBlur uses when given a size and sigma 0, as the released blur
// stack calls it: OpenCV's fixed tables up to size 7 ((1 2 1)/4, (1 4 6 4 1)/16 and its
// 7-tap table), gaussian_kernel(ksize, opencv_gaussian_sigma(ksize)) beyond.
std::vector<float> opencv_default_kernel(int ksize);
// Separable blur of one plane with `kernel` (odd length, taps in order) along both axes,
// border reflect-101.
std::vector<float> separable_blur(std::span<const float> plane, int width, int height,
                                  const std::vector<float>& kernel);
// separable_blur with gaussian_kernel(ksize, sigma).
std::vector<float> gaussian_blur(std::span<const float> plane, int width, int height, int ksize,
                                 double sigma);

// The window radius of OpenCV's bilateralFilter with d <= 0: cvRound(1.5 sigma_space), at
// least 1. cvRound rounds halves to even, so sigma_space 15 gives 22.
int bilateral_radius(double sigma_space);

// OpenCV's bilateralFilter(d = 0) on a float plane: over the circular window of
// bilateral_radius(sigma_space) (offsets with dx^2 + dy^2 <= r^2), the mean of the values
// weighted by exp(-(dx^2 + dy^2) / (2 sigma_space^2)) exp(-(v - v_centre)^2 /
// (2 sigma_colour^2)), border reflect-101. Like OpenCV it returns a copy when the plane's
// max - min is below FLT_EPSILON. The weights are evaluated to float precision (OpenCV
// interpolates the range weight in a table for float images, so the two differ at the level
// of that table's error). Throws std::invalid_argument on a size mismatch, a non-positive
// sigma or a non-finite value.
std::vector<float> bilateral_filter(std::span<const float> plane, int width, int height,
                                    double sigma_colour, double sigma_space);

// Per-pixel blur sigma from the ray distance t (t <= 0 or non-finite: the ray missed), in
// [0, 5.3]. All zero when every ray missed or the smoothed depth has an empty range.
std::vector<float> defocus_sigma_map(std::span<const float> ray_t, int width, int height);

// The blur stack of `image` sampled per pixel at sigma_map (width*height values, >= 0; a
// sigma at or past the last level gives the last level). Returns 3 planes.
std::vector<float> defocus_blur(const RgbView& image, std::span<const float> sigma_map);

// defocus_blur(image, defocus_sigma_map(ray_t, ...)).
std::vector<float> defocus_blur_from_ray_t(const RgbView& image, std::span<const float> ray_t);

}  // namespace st
