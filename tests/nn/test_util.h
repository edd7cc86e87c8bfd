// SPDX-License-Identifier: MIT
// Shared helpers of the nn tests: seeded random tensors and a central-difference gradient check
// (ggml's test-backend-ops style), with loss accumulation in double.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include "nn/init.h"
#include "nn/layer.h"
#include "nn/simd.h"
#include "nn/tensor.h"

namespace st::test {

inline Tensor random_tensor(int n, int c, int h, int w, uint64_t seed, float lo = -1, float hi = 1) {
  Tensor t(n, c, h, w);
  InitRng rng(seed);
  for (size_t i = 0; i < t.size(); ++i) t.data()[i] = lo + (hi - lo) * rng.uniform();
  return t;
}

inline Tensor random_like(const Tensor& x, uint64_t seed) { return random_tensor(x.n(), x.c(), x.h(), x.w(), seed); }

inline double dot(const Tensor& a, const Tensor& b) {
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) s += double(a.data()[i]) * b.data()[i];
  return s;
}

inline void randomize(Tensor& t, uint64_t seed, float scale) {
  InitRng rng(seed);
  for (size_t i = 0; i < t.size(); ++i) t.data()[i] = scale * (2 * rng.uniform() - 1);
}

struct GradCheckOptions {
  double eps = 1e-2;
  double rtol = 2e-2;
  double atol = 2e-4;
  size_t max_checks = 150;
  // Kinks within eps (leaky ReLU) are detected by the two one-sided differences disagreeing by
  // more than half the tolerance (away from kinks a piecewise-linear loss has equal one-sided
  // slopes). There the analytic value must equal one of the one-sided slopes; points where it
  // equals neither (several kinks in the step) are skipped, at most this fraction of them.
  double max_skip_fraction = 0.2;
  bool detect_kinks = true;  // off for smooth functions, whose one-sided slopes differ by f''*eps
};

/// Compares analytic[i] with (loss(v_i + e) - loss(v_i - e)) / 2e for a deterministic sample of
/// the `count` values (all of them when count <= max_checks).
inline void expect_gradient(const std::string& what, float* values, const float* analytic, size_t count,
                            const std::function<double()>& loss, const GradCheckOptions& o = {}) {
  const size_t step = count <= o.max_checks ? 1 : (count + o.max_checks - 1) / o.max_checks;
  size_t checked = 0, skipped = 0, failures = 0;
  const double base = loss();
  for (size_t i = (count > o.max_checks ? (count % step) / 2 : 0); i < count; i += step) {
    const float original = values[i];
    const float up = float(original + o.eps), down = float(original - o.eps);
    values[i] = up;
    const double f_up = loss();
    values[i] = down;
    const double f_down = loss();
    values[i] = original;
    const double numeric = (f_up - f_down) / (double(up) - double(down));
    const double right = (f_up - base) / (double(up) - original), left = (base - f_down) / (double(original) - down);
    ++checked;
    const double scale = std::max(std::fabs(right), std::fabs(left));
    const double a = analytic[i];
    const auto close = [&](double n) {
      return std::fabs(a - n) <= o.atol + o.rtol * std::max(std::fabs(a), std::fabs(n));
    };
    if (o.detect_kinks && std::fabs(right - left) > 0.5 * o.rtol * scale + o.atol) {
      // At a single kink the analytic derivative is the slope of the side the point lies on.
      if (close(right) || close(left)) continue;
      if (std::getenv("GRADCHECK_DEBUG"))
        std::printf("skip %s[%zu]: right %g left %g analytic %g\n", what.c_str(), i, right, left, a);
      ++skipped;  // several kinks inside [v - e, v + e]
      continue;
    }
    if (!close(numeric) && ++failures <= 5)
      ADD_FAILURE() << what << "[" << i << "]: analytic " << a << " vs numeric " << numeric;
  }
  EXPECT_EQ(failures, 0u) << what << ": " << failures << " of " << checked << " gradients wrong";
  EXPECT_LE(double(skipped), o.max_skip_fraction * double(checked) + (o.max_skip_fraction > 0 ? 2 : 0))
      << what << ": too many kinks skipped (" << skipped << " of " << checked << ")";
}

/// Gradient check of one layer for its input and every parameter, loss = <forward(x), r>.
inline void check_layer_gradients(Layer& layer, Tensor x, uint64_t seed, const GradCheckOptions& o = {}) {
  Tensor y = layer.forward(x, true);
  const Tensor r = random_like(y, seed);
  for (Parameter* p : layer.parameters()) p->grad.zero();
  Tensor gx = layer.backward(x, y, r, true);
  ASSERT_TRUE(gx.same_shape(x));
  auto loss = [&] { return dot(layer.forward(x, true), r); };
  expect_gradient(layer.describe() + " input", x.data(), gx.data(), x.size(), loss, o);
  for (Parameter* p : layer.parameters())
    expect_gradient(layer.describe() + " " + p->name, p->value.data(), p->grad.data(), p->value.size(), loss, o);
}

// The kernel paths this CPU can run (nn/simd.h): always the generic one, AVX-512 where present.
inline std::vector<kernel::Isa> runnable_isas() {
  std::vector<kernel::Isa> isas{kernel::Isa::Generic};
  if (kernel::cpu_has_avx512()) isas.push_back(kernel::Isa::Avx512);
  return isas;
}

// Runs the kernels of one path while in scope, then restores the previous choice.
class IsaScope {
 public:
  explicit IsaScope(kernel::Isa isa) : saved_(kernel::active_isa()) { kernel::set_isa(isa); }
  ~IsaScope() { kernel::set_isa(saved_); }
  IsaScope(const IsaScope&) = delete;
  IsaScope& operator=(const IsaScope&) = delete;

 private:
  kernel::Isa saved_;
};

}  // namespace st::test
