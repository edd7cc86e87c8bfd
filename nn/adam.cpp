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
  const float fb1 = float(b1), fb2 = float(b2), frate = float(rate_t), eps = float(options_.epsilon);
  parallel_for(params_.size(), [&](size_t i) {
    Parameter& p = *params_[i];
    float *w = p.value.data(), *m = m_[i].data(), *v = v_[i].data();
    const float* g = p.grad.data();
    for (size_t j = 0; j < p.value.size(); ++j) {
      m[j] = fb1 * m[j] + (1.0f - fb1) * g[j];
      v[j] = fb2 * v[j] + (1.0f - fb2) * g[j] * g[j];
      w[j] -= frate * m[j] / (std::sqrt(v[j]) + eps);
    }
  });
}

void Adam::zero_grad() {
  for (Parameter* p : params_) p->grad.zero();
}

}  // namespace st
