// Fitting the replacements of apps/lib/simplify/graph_edit.h to a shader's own values:
// robust nonlinear least squares (Ceres, Huber loss) on samples of a node over rendered
// frames, so that a few pixels where the value does something else (an edge, a miss) do not
// pull the fit away from where it holds.
#pragma once

#include <span>
#include <vector>

#include "apps/lib/simplify/graph_edit.h"

namespace st {

struct FitOptions {
  int degree = 2;
  int max_iterations = 50;
};

struct FitResult {
  Polynomial polynomial;
  double rms_error = 0;  // over the samples, of the fitted polynomial
};

// y[i] ~ polynomial(x[i * inputs.size() ...]): one row of x per sample, one column per entry
// of `inputs` (Program::inputs slots, recorded in the result). Inputs are centred and scaled
// by their mean and standard deviation first. Throws std::invalid_argument on mismatched
// sizes or fewer samples than terms.
FitResult fit_polynomial(std::span<const double> x, std::span<const double> y, const std::vector<uint32_t>& inputs,
                         const FitOptions& options = {});

// The s in full ~ before + (kept - before) * s (a loop's final value from fewer iterations),
// robustly; 1 when kept never differs from before.
double fit_extrapolation(std::span<const double> before, std::span<const double> kept, std::span<const double> full);

}  // namespace st
