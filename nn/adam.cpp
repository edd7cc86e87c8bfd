// SPDX-License-Identifier: MIT
#include "nn/adam.h"

#include <cmath>
#include <stdexcept>

#include "nn/parallel.h"

namespace st {

Adam::Adam(std::vector<Parameter*> parameters, AdamOptions options)
    : params_(std::move(parameters)), options_(std::move(options)) {
  for (Parameter* p : params_) {
    m_.emplace_back(p->value.n(), p->value.c(), p->value.h(), p->value.w());
    v_.emplace_back(p->value.n(), p->value.c(), p->value.h(), p->value.w());
  }
}

double Adam::current_learning_rate() const {
  const double base = options_.learning_rate;
  return options_.schedule ? options_.schedule(step_ + 1, base) : base;
}

void Adam::step() {
  const double rate = current_learning_rate();
  ++step_;
  const double b1 = options_.beta1, b2 = options_.beta2;
  const double rate_t = rate * std::sqrt(1.0 - std::pow(b2, double(step_))) / (1.0 - std::pow(b1, double(step_)));
  const double eps = options_.epsilon;
  // Arithmetic in double (state stored as float): a few hundred thousand scalars, negligible
  // cost, and the update then matches the formula to float rounding.
  parallel_for(params_.size(), [&](size_t i) {
    Parameter& p = *params_[i];
    float *w = p.value.data(), *m = m_[i].data(), *v = v_[i].data();
    const float* g = p.grad.data();
    for (size_t j = 0; j < p.value.size(); ++j) {
      const double mj = b1 * m[j] + (1.0 - b1) * g[j];
      const double vj = b2 * v[j] + (1.0 - b2) * double(g[j]) * g[j];
      m[j] = float(mj);
      v[j] = float(vj);
      w[j] = float(w[j] - rate_t * mj / (std::sqrt(vj) + eps));
    }
  });
}

void Adam::zero_grad() {
  for (Parameter* p : params_) p->grad.zero();
}

}  // namespace st
