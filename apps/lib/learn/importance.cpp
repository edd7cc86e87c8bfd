#include "apps/lib/learn/importance.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "nn/loss.h"

namespace st {
namespace {

// The rows [y0, y0 + h) and columns [x0, x0 + w) of every channel of image 0 of `t`.
Tensor crop(const Tensor& t, int y0, int x0, int h, int w) {
  Tensor out = Tensor::uninitialized(1, t.c(), h, w);
  for (int c = 0; c < t.c(); ++c)
    for (int y = 0; y < h; ++y)
      std::memcpy(out.plane(0, c) + size_t(y) * w, t.plane(0, c) + size_t(y0 + y) * t.w() + x0, size_t(w) * sizeof(float));
  return out;
}

}  // namespace

ImageImportance image_importance(DenoiseNet& net, const Tensor& z, const Tensor& target, int tile) {
  if (z.n() != 1 || target.n() != 1 || z.c() != net.config().input_channels || target.c() != net.config().output_channels ||
      net.output_size(z.h()) != target.h() || net.output_size(z.w()) != target.w())
    throw std::invalid_argument("image_importance: input " + z.shape_string() + " and target " + target.shape_string() +
                                " do not fit the network " + net.describe());
  if (tile < 1) throw std::invalid_argument("image_importance: tile must be positive");
  const int margin = (z.h() - target.h()) / 2;
  const double pixels = double(target.h()) * target.w();
  ImageImportance result;
  std::vector<double> sums(size_t(z.c()), 0.0);
  for (int ty = 0; ty < target.h(); ty += tile)
    for (int tx = 0; tx < target.w(); tx += tile) {
      const int th = std::min(tile, target.h() - ty), tw = std::min(tile, target.w() - tx);
      const Tensor x = crop(z, ty, tx, th + 2 * margin, tw + 2 * margin);
      const Tensor y = net.forward(x);
      LossResult loss = l2_loss(y, crop(target, ty, tx, th, tw));
      // l2_loss is the mean over this tile; L is the mean over the whole output.
      const double share = double(th) * tw / pixels;
      result.loss += loss.value * share;
      for (size_t i = 0; i < loss.grad.size(); ++i) loss.grad.data()[i] = float(loss.grad.data()[i] * share);
      const Tensor g = net.backward(loss.grad, true);
      for (int c = 0; c < z.c(); ++c) {
        const float* gp = g.plane(0, c);
        const float* xp = x.plane(0, c);
        double s = 0;
        for (size_t i = 0; i < x.plane_size(); ++i) s += double(gp[i]) * xp[i];
        sums[size_t(c)] += s;
      }
    }
  const double input_pixels = double(z.h()) * z.w();
  result.signed_scores.resize(sums.size());
  for (size_t c = 0; c < sums.size(); ++c) result.signed_scores[c] = sums[c] / input_pixels;
  return result;
}

void TaylorImportance::add(const ImageImportance& image) {
  if (sum_abs_.empty()) sum_abs_.assign(image.signed_scores.size(), 0.0);
  if (image.signed_scores.size() != sum_abs_.size())
    throw std::invalid_argument("TaylorImportance: images with " + std::to_string(image.signed_scores.size()) + " and " +
                                std::to_string(sum_abs_.size()) + " channels");
  for (size_t c = 0; c < sum_abs_.size(); ++c) sum_abs_[c] += std::abs(image.signed_scores[c]);
  ++images_;
}

std::vector<double> TaylorImportance::theta() const {
  std::vector<double> t = sum_abs_;
  for (double& v : t) v /= std::max(1, images_);
  return t;
}

}  // namespace st
