// ꟻLIP (LDR), the perceptual difference of Andersson et al., "FLIP: A Difference Evaluator
// for Alternating Images" (HPG 2020), implemented from the paper's description:
//  1. both sRGB images go to the opponent space YCxCz (via linear RGB and XYZ, D65 white);
//  2. colour pipeline: each channel is convolved with its contrast-sensitivity filter (a sum
//     of Gaussians in visual degrees; edge replication at borders), the result is taken back
//     to linear RGB, clamped to [0,1], converted to CIELAB and Hunt-adjusted (a, b scaled by
//     L/100); the HyAB distance |dL| + |(da, db)| raised to q_c = 0.7 is remapped so that
//     p_c * c_max maps to p_t (c_max: the distance of pure green to pure blue);
//  3. feature pipeline: on the normalised luminance (Y + 16) / 116 of the unfiltered images,
//     first (edges) and second (points) derivative-of-Gaussian filters with sigma = 0.5 w ppd
//     (w = 0.082 degrees), positive and negative weights normalised to +-1; the feature
//     difference is (max(|edge| diff, |point| diff) / sqrt 2) ^ q_f, q_f = 0.5;
//  4. per-pixel error = colour_error ^ (1 - feature_error); the mean over pixels is the score.
#pragma once

#include <vector>

#include "apps/lib/image/metrics.h"

namespace st {

struct FlipResult {
  double mean = 0;         // the ꟻLIP score, in [0, 1]
  std::vector<float> map;  // per-pixel error, width*height
};

// Inputs are planar sRGB in [0, 1] (values outside are clamped). ppd: pixels per degree of
// visual angle; 67 is the published default (0.7 m from a 0.7 m wide 4K monitor).
FlipResult flip_ldr(const RgbView& reference, const RgbView& test, double pixels_per_degree = 67.0);

}  // namespace st
