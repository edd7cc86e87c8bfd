// SPDX-License-Identifier: MIT
// Parameters, the Layer interface and Module (anything with named parameters).
//
// A layer's forward is a pure function of its input and parameters; the caller (Sequential)
// keeps the forward's input and output and hands both back to backward, so no layer hides
// activation copies. backward ADDS into the parameter gradients (call zero_grad between steps).
#pragma once

#include <memory>
#include <utility>
#include <string>
#include <vector>

#include "nn/tensor.h"

namespace st {

/// A trainable tensor and its gradient (same shape). `name` is unique within a Module and is the
/// key under which checkpoints store it.
struct Parameter {
  std::string name;
  Tensor value;
  Tensor grad;
  Parameter(std::string n, int a, int b, int c, int d) : name(std::move(n)), value(a, b, c, d), grad(a, b, c, d) {}
};

class Layer {
 public:
  virtual ~Layer() = default;
  /// One line naming the layer and its options, e.g. "conv2d 48->48 k3 d2 s1 valid bias lrelu".
  virtual std::string describe() const = 0;
  /// Output shape for an input of shape (n, c, h, w); throws std::invalid_argument if invalid.
  virtual void output_shape(int& n, int& c, int& h, int& w) const = 0;
  /// y = f(x). `training` selects batch statistics in batch norm; other layers ignore it.
  virtual Tensor forward(const Tensor& x, bool training) = 0;
  /// Given x, y = forward(x) and dL/dy: adds dL/dparams into the parameter grads and returns
  /// dL/dx (an empty Tensor when need_grad_x is false).
  virtual Tensor backward(const Tensor& x, const Tensor& y, const Tensor& grad_y, bool need_grad_x) = 0;
  virtual std::vector<Parameter*> parameters() { return {}; }
  /// Non-trained state that checkpoints must keep (batch-norm running statistics).
  virtual std::vector<std::pair<std::string, Tensor*>> buffers() { return {}; }
};

/// Something with named parameters and an architecture description: what Adam optimises and
/// what a checkpoint stores. describe() must identify the architecture exactly (a checkpoint
/// refuses to load into a Module whose description differs).
class Module {
 public:
  virtual ~Module() = default;
  virtual std::string describe() const = 0;
  virtual std::vector<Parameter*> parameters() = 0;
  virtual std::vector<std::pair<std::string, Tensor*>> buffers() { return {}; }
  void zero_grad();
  /// Total number of trainable scalars.
  size_t parameter_count();
};

/// Layers applied in order; forward keeps every activation for backward.
class Sequential {
 public:
  void add(std::unique_ptr<Layer> layer) { layers_.push_back(std::move(layer)); }
  /// training = true keeps the activations for backward(); false frees each as it is consumed.
  Tensor forward(const Tensor& x, bool training);
  /// Needs a preceding forward(x, true). Returns dL/dx when need_grad_x, else an empty Tensor.
  Tensor backward(const Tensor& grad_y, bool need_grad_x);
  std::vector<Parameter*> parameters();
  std::vector<std::pair<std::string, Tensor*>> buffers();
  std::string describe() const;
  size_t size() const { return layers_.size(); }
  Layer& layer(size_t i) { return *layers_[i]; }
  const Layer& layer(size_t i) const { return *layers_[i]; }
  void output_shape(int& n, int& c, int& h, int& w) const;
  /// For a model that computes some layers together: installs the activations a training
  /// forward would have kept (the input, then every layer's output), for backward().
  void set_training_activations(std::vector<Tensor> activations);
  /// The activations the last training forward kept, for a model that runs its own backward
  /// (it drops them as it goes, as backward() does).
  std::vector<Tensor>& training_activations() { return activations_; }
  /// Drops cached activations (memory) without running backward.
  void clear_cache() { activations_.clear(); }

 private:
  std::vector<std::unique_ptr<Layer>> layers_;
  std::vector<Tensor> activations_;  // activations_[i] = input of layer i; last = output
};

}  // namespace st
