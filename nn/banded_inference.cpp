// SPDX-License-Identifier: MIT
#include "nn/banded_inference.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "nn/model.h"
#include "nn/parallel.h"

namespace st {

namespace {

// Rows [row0, row0 + rows) of every plane of t.
Tensor rows_of(const Tensor& t, int row0, int rows) {
  Tensor band = Tensor::uninitialized(t.n(), t.c(), rows, t.w());
  parallel_for(size_t(t.n()) * t.c(), [&](size_t k) {
    const int b = int(k / t.c()), c = int(k % t.c());
    std::copy_n(t.plane(b, c) + size_t(row0) * t.w(), size_t(rows) * t.w(), band.plane(b, c));
  });
  return band;
}

class Fp32Banded final : public BandedInference {
 public:
  Fp32Banded(DenoiseNet& net, int n, int height, int width, const Tensor* late)
      : net_(net), late_(late), front_(Tensor::uninitialized(n, net.config().width, height, width)) {}

  void add_rows(const Tensor& band, int row0) override {
    if (band.n() != front_.n() || band.w() != front_.w() || row0 < 0 || row0 + band.h() > front_.h())
      throw std::invalid_argument("banded inference: rows " + std::to_string(row0) + ".. of shape " +
                                  band.shape_string() + " do not fit the image " + front_.shape_string());
    const Tensor late_rows = late_ ? rows_of(*late_, row0, band.h()) : Tensor();
    const Tensor h = net_.infer_front(band, late_ ? &late_rows : nullptr);
    parallel_for(size_t(h.n()) * h.c(), [&](size_t k) {
      const int b = int(k / h.c()), c = int(k % h.c());
      std::copy_n(h.plane(b, c), h.plane_size(), front_.plane(b, c) + size_t(row0) * front_.w());
    });
  }

  Tensor finish() override { return net_.infer_back(front_); }

 private:
  DenoiseNet& net_;
  const Tensor* late_;
  Tensor front_;  // layer 4's output over the whole image
};

}  // namespace

std::unique_ptr<BandedInference> banded_inference(DenoiseNet& net, int n, int height, int width, const Tensor* late) {
  return std::make_unique<Fp32Banded>(net, n, height, width, late);
}

}  // namespace st
