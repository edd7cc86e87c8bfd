// SPDX-License-Identifier: MIT
#include "nn/tensor.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <new>
#include <stdexcept>

#include "nn/block_cache.h"

namespace st {

namespace {
float* allocate_floats(size_t count) { return count == 0 ? nullptr : memory::allocate(count * sizeof(float)); }
}  // namespace

void Tensor::AlignedFree::operator()(float* p) const { memory::release(p); }

Tensor::Tensor(int n, int c, int h, int w) : n_(n), c_(c), h_(h), w_(w) {
  if (n < 0 || c < 0 || h < 0 || w < 0)
    throw std::invalid_argument("Tensor: negative dimension in " + shape_string());
  size_ = size_t(n) * size_t(c) * size_t(h) * size_t(w);
  data_.reset(allocate_floats(size_));
  if (size_) std::memset(data_.get(), 0, size_ * sizeof(float));
}

Tensor Tensor::uninitialized(int n, int c, int h, int w) {
  Tensor t;
  if (n < 0 || c < 0 || h < 0 || w < 0)
    throw std::invalid_argument("Tensor: negative dimension in (" + std::to_string(n) + ", " + std::to_string(c) +
                                ", " + std::to_string(h) + ", " + std::to_string(w) + ")");
  t.n_ = n; t.c_ = c; t.h_ = h; t.w_ = w;
  t.size_ = size_t(n) * size_t(c) * size_t(h) * size_t(w);
  t.data_.reset(allocate_floats(t.size_));
  return t;
}

Tensor::Tensor(const Tensor& o) : n_(o.n_), c_(o.c_), h_(o.h_), w_(o.w_), size_(o.size_) {
  data_.reset(allocate_floats(size_));
  if (size_) std::memcpy(data_.get(), o.data_.get(), size_ * sizeof(float));
}

Tensor& Tensor::operator=(const Tensor& o) {
  if (this != &o) {
    Tensor copy(o);
    *this = std::move(copy);
  }
  return *this;
}

Tensor::Tensor(Tensor&& o) noexcept
    : n_(o.n_), c_(o.c_), h_(o.h_), w_(o.w_), size_(o.size_), data_(std::move(o.data_)) {
  o.n_ = o.c_ = o.h_ = o.w_ = 0;
  o.size_ = 0;
}

Tensor& Tensor::operator=(Tensor&& o) noexcept {
  n_ = o.n_; c_ = o.c_; h_ = o.h_; w_ = o.w_; size_ = o.size_;
  data_ = std::move(o.data_);
  o.n_ = o.c_ = o.h_ = o.w_ = 0;
  o.size_ = 0;
  return *this;
}

std::string Tensor::shape_string() const {
  return std::string("(") + std::to_string(n_) + ", " + std::to_string(c_) + ", " + std::to_string(h_) + ", " +
         std::to_string(w_) + ")";
}

void Tensor::fill(float value) { std::fill(data_.get(), data_.get() + size_, value); }

void Tensor::reshape(int n, int c, int h, int w) {
  if (n < 0 || c < 0 || h < 0 || w < 0 || size_t(n) * c * h * w != size_)
    throw std::invalid_argument("Tensor::reshape: cannot view " + shape_string() + " as (" + std::to_string(n) +
                                ", " + std::to_string(c) + ", " + std::to_string(h) + ", " + std::to_string(w) + ")");
  n_ = n; c_ = c; h_ = h; w_ = w;
}

void check_same_shape(const Tensor& a, const Tensor& b, const char* what) {
  if (!a.same_shape(b))
    throw std::invalid_argument(std::string(what) + ": expected shape " + a.shape_string() + ", got " +
                                b.shape_string());
}

}  // namespace st
