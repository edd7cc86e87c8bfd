// SPDX-License-Identifier: MIT
#include "nn/loss.h"

#include <cmath>
#include <stdexcept>
#include <vector>

#include "nn/activations.h"
#include "nn/parallel.h"

namespace st {

namespace {
void check_pair(const Tensor& p, const Tensor& t, const char* what) {
  check_same_shape(p, t, what);
  if (p.empty()) throw std::invalid_argument(std::string(what) + ": empty tensors");
}

// Sums fn(i) over [0, count) in double, in fixed chunks reduced in order.
template <typename Fn>
double chunked_sum(size_t count, Fn fn) {
  constexpr size_t kChunk = 1 << 15;
  const size_t chunks = (count + kChunk - 1) / kChunk;
  std::vector<double> partial(chunks, 0.0);
  parallel_for(chunks, [&](size_t t) {
    double s = 0;
    const size_t end = std::min(count, (t + 1) * kChunk);
    for (size_t i = t * kChunk; i < end; ++i) s += fn(i);
    partial[t] = s;
  });
  double total = 0;
  for (double s : partial) total += s;
  return total;
}
}  // namespace

LossResult l2_loss(const Tensor& prediction, const Tensor& target) {
  check_pair(prediction, target, "l2 loss");
  LossResult r;
  r.grad = Tensor(prediction.n(), prediction.c(), prediction.h(), prediction.w());
  const float *p = prediction.data(), *t = target.data();
  float* g = r.grad.data();
  const double inv = 1.0 / double(prediction.size());
  const float scale = float(2.0 * inv);
  r.value = chunked_sum(prediction.size(), [&](size_t i) {
              const float d = p[i] - t[i];
              g[i] = scale * d;
              return double(d) * d;
            }) * inv;
  return r;
}

LossResult l1_loss(const Tensor& prediction, const Tensor& target) {
  check_pair(prediction, target, "l1 loss");
  LossResult r;
  r.grad = Tensor(prediction.n(), prediction.c(), prediction.h(), prediction.w());
  const float *p = prediction.data(), *t = target.data();
  float* g = r.grad.data();
  const double inv = 1.0 / double(prediction.size());
  const float scale = float(inv);
  r.value = chunked_sum(prediction.size(), [&](size_t i) {
              const float d = p[i] - t[i];
              g[i] = d > 0 ? scale : (d < 0 ? -scale : 0.0f);
              return std::fabs(double(d));
            }) * inv;
  return r;
}

LossResult bce_with_logits(const Tensor& logits, float label) {
  if (logits.empty()) throw std::invalid_argument("bce loss: empty logits");
  LossResult r;
  r.grad = Tensor(logits.n(), logits.c(), logits.h(), logits.w());
  const float* z = logits.data();
  float* g = r.grad.data();
  const double inv = 1.0 / double(logits.size());
  r.value = chunked_sum(logits.size(), [&](size_t i) {
              const double v = z[i];
              g[i] = float((sigmoid(z[i]) - label) * inv);
              return std::max(v, 0.0) - v * label + std::log1p(std::exp(-std::fabs(v)));
            }) * inv;
  return r;
}

// ---- SSIM ------------------------------------------------------------------------------
// Per image and channel, with a separable Gaussian window G (valid positions only):
//   mx = G*x, my = G*y, exx = G*x^2, eyy = G*y^2, exy = G*xy
//   S = (2 mx my + C1)(2 (exy - mx my) + C2) / ((mx^2 + my^2 + C1)(exx - mx^2 + eyy - my^2 + C2))
// dS/dx = G^T*(dS/dmx) + 2x G^T*(dS/dexx) + y G^T*(dS/dexy), with G^T the adjoint (scatter).
namespace {

std::vector<double> gaussian_window(int size, double sigma) {
  std::vector<double> w(size);
  double sum = 0;
  for (int i = 0; i < size; ++i) {
    const double d = i - (size - 1) / 2.0;
    w[i] = std::exp(-d * d / (2 * sigma * sigma));
    sum += w[i];
  }
  for (double& v : w) v /= sum;
  return w;
}

// Valid separable filter of an h x w plane -> (h-k+1) x (w-k+1).
void filter_valid(const double* in, int h, int w, const std::vector<double>& g, double* out, std::vector<double>& tmp) {
  const int k = int(g.size()), ho = h - k + 1, wo = w - k + 1;
  tmp.assign(size_t(h) * wo, 0.0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < wo; ++x) {
      double s = 0;
      for (int i = 0; i < k; ++i) s += g[i] * in[size_t(y) * w + x + i];
      tmp[size_t(y) * wo + x] = s;
    }
  for (int y = 0; y < ho; ++y)
    for (int x = 0; x < wo; ++x) {
      double s = 0;
      for (int i = 0; i < k; ++i) s += g[i] * tmp[size_t(y + i) * wo + x];
      out[size_t(y) * wo + x] = s;
    }
}

// Adjoint of filter_valid: (h-k+1) x (w-k+1) -> h x w.
void filter_adjoint(const double* in, int h, int w, const std::vector<double>& g, double* out, std::vector<double>& tmp) {
  const int k = int(g.size()), ho = h - k + 1, wo = w - k + 1;
  tmp.assign(size_t(h) * wo, 0.0);
  for (int y = 0; y < ho; ++y)
    for (int x = 0; x < wo; ++x)
      for (int i = 0; i < k; ++i) tmp[size_t(y + i) * wo + x] += g[i] * in[size_t(y) * wo + x];
  for (size_t i = 0; i < size_t(h) * w; ++i) out[i] = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < wo; ++x)
      for (int i = 0; i < k; ++i) out[size_t(y) * w + x + i] += g[i] * tmp[size_t(y) * wo + x];
}

// Sum of SSIM over the valid positions of one plane; adds d(sum)/dx * grad_scale into grad.
double ssim_plane(const float* xp, const float* yp, int h, int w, const SsimOptions& o, float* grad, double grad_scale) {
  const auto g = gaussian_window(o.window, o.sigma);
  const int k = o.window, ho = h - k + 1, wo = w - k + 1;
  const size_t n = size_t(h) * w, no = size_t(ho) * wo;
  const double c1 = (0.01 * o.data_range) * (0.01 * o.data_range), c2 = (0.03 * o.data_range) * (0.03 * o.data_range);
  std::vector<double> x(n), y(n), xx(n), yy(n), xy(n), tmp;
  for (size_t i = 0; i < n; ++i) {
    x[i] = xp[i];
    y[i] = yp[i];
    xx[i] = x[i] * x[i];
    yy[i] = y[i] * y[i];
    xy[i] = x[i] * y[i];
  }
  std::vector<double> mx(no), my(no), exx(no), eyy(no), exy(no);
  filter_valid(x.data(), h, w, g, mx.data(), tmp);
  filter_valid(y.data(), h, w, g, my.data(), tmp);
  filter_valid(xx.data(), h, w, g, exx.data(), tmp);
  filter_valid(yy.data(), h, w, g, eyy.data(), tmp);
  filter_valid(xy.data(), h, w, g, exy.data(), tmp);
  double total = 0;
  std::vector<double> d_mx(no), d_exx(no), d_exy(no);
  for (size_t i = 0; i < no; ++i) {
    const double a1 = 2 * mx[i] * my[i] + c1, a2 = 2 * (exy[i] - mx[i] * my[i]) + c2;
    const double b1 = mx[i] * mx[i] + my[i] * my[i] + c1, b2 = exx[i] - mx[i] * mx[i] + eyy[i] - my[i] * my[i] + c2;
    const double s = a1 * a2 / (b1 * b2);
    total += s;
    d_mx[i] = s * (2 * my[i] / a1 - 2 * my[i] / a2 - 2 * mx[i] / b1 + 2 * mx[i] / b2) * grad_scale;
    d_exx[i] = -s / b2 * grad_scale;
    d_exy[i] = 2 * s / a2 * grad_scale;
  }
  if (grad) {
    std::vector<double> a(n), b(n), c(n);
    filter_adjoint(d_mx.data(), h, w, g, a.data(), tmp);
    filter_adjoint(d_exx.data(), h, w, g, b.data(), tmp);
    filter_adjoint(d_exy.data(), h, w, g, c.data(), tmp);
    for (size_t i = 0; i < n; ++i) grad[i] += float(a[i] + 2 * x[i] * b[i] + y[i] * c[i]);
  }
  return total;
}

double ssim_impl(const Tensor& p, const Tensor& t, const SsimOptions& o, Tensor* grad) {
  check_pair(p, t, "ssim");
  if (o.window < 1 || o.window % 2 == 0) throw std::invalid_argument("ssim: window size must be odd");
  if (p.h() < o.window || p.w() < o.window)
    throw std::invalid_argument("ssim: images " + p.shape_string() + " are smaller than the " +
                                std::to_string(o.window) + "-pixel window");
  const size_t planes = size_t(p.n()) * p.c();
  const double positions = double(planes) * (p.h() - o.window + 1) * (p.w() - o.window + 1);
  std::vector<double> sums(planes);
  // d(1 - mean)/dx = -(1/positions) d(sum)/dx
  parallel_for(planes, [&](size_t i) {
    sums[i] = ssim_plane(p.data() + i * p.plane_size(), t.data() + i * p.plane_size(), p.h(), p.w(), o,
                         grad ? grad->data() + i * p.plane_size() : nullptr, -1.0 / positions);
  });
  double total = 0;
  for (double s : sums) total += s;
  return total / positions;
}

class SsimPerceptual final : public PerceptualLoss {
 public:
  std::string name() const override { return "ssim"; }
  LossResult evaluate(const Tensor& prediction, const Tensor& target) const override {
    return ssim_loss(prediction, target);
  }
};

}  // namespace

double ssim(const Tensor& prediction, const Tensor& target, const SsimOptions& options) {
  return ssim_impl(prediction, target, options, nullptr);
}

LossResult ssim_loss(const Tensor& prediction, const Tensor& target, const SsimOptions& options) {
  LossResult r;
  r.grad = Tensor(prediction.n(), prediction.c(), prediction.h(), prediction.w());
  r.value = 1.0 - ssim_impl(prediction, target, options, &r.grad);
  return r;
}

std::unique_ptr<PerceptualLoss> make_perceptual_loss(const std::string& name) {
  if (name == "ssim") return std::make_unique<SsimPerceptual>();
  throw std::invalid_argument("unknown perceptual loss '" + name + "' (available: ssim)");
}

LossResult basic_loss(const Tensor& prediction, const Tensor& target, const PerceptualLoss* perceptual, double alpha) {
  LossResult r = l2_loss(prediction, target);
  if (!perceptual || alpha == 0) return r;
  LossResult p = perceptual->evaluate(prediction, target);
  r.value += alpha * p.value;
  const float a = float(alpha);
  for (size_t i = 0; i < r.grad.size(); ++i) r.grad.data()[i] += a * p.grad.data()[i];
  return r;
}

}  // namespace st
