// Local Laplacian sharpening, one of the targets of learned post-processing (the paper §5.3):
// a network learns to turn a noisy 1-sample render into this filtered image. It is the fast
// local Laplacian filter of Paris, Hasinoff and Kautz ("Local Laplacian Filters", SIGGRAPH
// 2011) in the form the paper's released implementation uses (that of the Halide example):
//   grey = 0.299 R + 0.587 G + 0.114 B;
//   for K intensity levels g_k = k/(K-1), the remapped images
//     r_k = beta (grey - g_k) + g_k + alpha f exp(-f^2/2),
//     f = (clip(floor(256(K-1) grey), 0, 256(K-1)) - 256 k) / 256;
//   at every level of a J-level pyramid, the Laplacian coefficient is interpolated between the
//   Laplacian pyramids of the two r_k that bracket (K-1) times the Gaussian pyramid of grey
//   there (the coarsest level likewise from the r_k's coarsest Gaussian levels);
//   the collapsed pyramid out_grey gives out = clip(out_grey (RGB + eps) / (grey + eps), 0, 1).
// Pyramid steps: down = symmetric (edge-repeating) 1-pixel pad, then the 4x4 kernel
// (1,3,3,1)^T (1,3,3,1) / 64 at stride 2; up = nearest x2, then (9 U(x,y) + 3 U(x-1,y) +
// 3 U(x,y-1) + U(x-1,y-1)) / 16 with index -1 read as 0.
#pragma once

#include <span>
#include <vector>

#include "apps/lib/image/metrics.h"

namespace st {

struct LocalLaplacianOptions {
  double alpha = 1.0 / 7, beta = 1, epsilon = 0.01;  // epsilon must be > 0
  int levels = 8;          // K intensity levels, >= 2
  int pyramid_levels = 7;  // J; width and height must be multiples of 2^(J-1)
};

// Planar RGB in [0, 1] in, planar RGB in [0, 1] out. Throws std::invalid_argument on a size
// that is not a multiple of 2^(J-1), a data size that is not 3 width height, or bad options.
std::vector<float> local_laplacian(const RgbView& image, const LocalLaplacianOptions& options = {});

// The pyramid steps, exposed for tests: one plane of width x height in, (width/2) x (height/2)
// (width and height even) or (2 width) x (2 height) out.
std::vector<float> local_laplacian_down(std::span<const float> plane, int width, int height);
std::vector<float> local_laplacian_up(std::span<const float> plane, int width, int height);

}  // namespace st
