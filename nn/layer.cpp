// SPDX-License-Identifier: MIT
#include "nn/layer.h"

#include <stdexcept>

namespace st {

void Module::zero_grad() {
  for (Parameter* p : parameters()) p->grad.zero();
}

size_t Module::parameter_count() {
  size_t total = 0;
  for (Parameter* p : parameters()) total += p->value.size();
  return total;
}

Tensor Sequential::forward(const Tensor& x, bool training) {
  activations_.clear();
  if (layers_.empty()) return x;
  if (!training) {
    Tensor current = layers_[0]->forward(x, false);
    for (size_t i = 1; i < layers_.size(); ++i) current = layers_[i]->forward(current, false);
    return current;
  }
  activations_.reserve(layers_.size() + 1);
  activations_.push_back(x);
  for (auto& layer : layers_) activations_.push_back(layer->forward(activations_.back(), true));
  return activations_.back();
}

void Sequential::set_training_activations(std::vector<Tensor> activations) {
  if (activations.size() != layers_.size() + 1)
    throw std::logic_error("Sequential::set_training_activations: expected one tensor per layer plus the input");
  activations_ = std::move(activations);
}

Tensor Sequential::backward(const Tensor& grad_y, bool need_grad_x) {
  if (activations_.size() != layers_.size() + 1)
    throw std::logic_error("Sequential::backward without a preceding training forward");
  check_same_shape(activations_.back(), grad_y, "Sequential::backward: output gradient");
  Tensor grad = grad_y;
  for (size_t i = layers_.size(); i-- > 0;) {
    bool need = need_grad_x || i > 0;
    grad = layers_[i]->backward(activations_[i], activations_[i + 1], grad, need);
    activations_.pop_back();  // output of layer i no longer needed
  }
  activations_.clear();
  return need_grad_x ? std::move(grad) : Tensor();
}

std::vector<Parameter*> Sequential::parameters() {
  std::vector<Parameter*> all;
  for (auto& layer : layers_)
    for (Parameter* p : layer->parameters()) all.push_back(p);
  return all;
}

std::vector<std::pair<std::string, Tensor*>> Sequential::buffers() {
  std::vector<std::pair<std::string, Tensor*>> all;
  for (auto& layer : layers_)
    for (auto& b : layer->buffers()) all.push_back(b);
  return all;
}

std::string Sequential::describe() const {
  std::string text;
  for (const auto& layer : layers_) text += layer->describe() + ";";
  return text;
}

void Sequential::output_shape(int& n, int& c, int& h, int& w) const {
  for (const auto& layer : layers_) layer->output_shape(n, c, h, w);
}

}  // namespace st
