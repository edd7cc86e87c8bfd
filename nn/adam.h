// SPDX-License-Identifier: MIT
// Adam with TensorFlow's update (the reference trains with tf.train.AdamOptimizer):
//   t += 1; m = b1 m + (1-b1) g; v = b2 v + (1-b2) g^2
//   lr_t = lr * sqrt(1 - b2^t) / (1 - b1^t);  theta -= lr_t * m / (sqrt(v) + eps)
// (eps is TF's "epsilon hat", applied after bias correction of the step size).
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "nn/layer.h"

namespace st {

struct AdamOptions {
  double learning_rate = 1e-4;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double epsilon = 1e-8;
  /// Optional schedule: learning rate used for step t (1-based) given the base rate.
  std::function<double(int64_t step, double base_rate)> schedule;
};

class Adam {
 public:
  Adam(std::vector<Parameter*> parameters, AdamOptions options = {});
  /// One update from the current gradients (does not clear them).
  void step();
  void zero_grad();
  int64_t step_count() const { return step_; }
  /// Rate that the next step() will use (after the schedule).
  double current_learning_rate() const;
  AdamOptions& options() { return options_; }

  // State, for checkpoints: per parameter first and second moments (same shapes).
  const std::vector<Parameter*>& parameters() const { return params_; }
  std::vector<Tensor>& first_moments() { return m_; }
  std::vector<Tensor>& second_moments() { return v_; }
  const std::vector<Tensor>& first_moments() const { return m_; }
  const std::vector<Tensor>& second_moments() const { return v_; }
  void set_step_count(int64_t t) { step_ = t; }

 private:
  std::vector<Parameter*> params_;
  AdamOptions options_;
  std::vector<Tensor> m_, v_;
  int64_t step_ = 0;
};

}  // namespace st
