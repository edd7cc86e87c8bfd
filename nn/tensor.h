// SPDX-License-Identifier: MIT
// Tensor: a dense float32 array of shape (N, C, H, W), the one dimension order of nn/.
//
// Layout is NCHW, row-major: element (n, c, y, x) lives at ((n*C + c)*H + y)*W + x, so each
// channel of each image is one contiguous H*W plane (the layout the renderer writes trace
// planes in). Non-image data uses the same type: a batch of vectors is (N, C, 1, 1), a batch
// of 1-D sequences (boids) is (N, C, 1, L). Storage is 64-byte aligned and owned; copies are
// deep (a Tensor is a value).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace st {

class Tensor {
 public:
  Tensor() = default;
  /// Zero-filled tensor of shape (n, c, h, w); throws std::invalid_argument on a negative size.
  Tensor(int n, int c, int h, int w);
  /// Tensor whose contents are unspecified: for outputs a kernel overwrites completely (saves a
  /// pass over memory on every layer).
  static Tensor uninitialized(int n, int c, int h, int w);
  Tensor(const Tensor& other);
  Tensor& operator=(const Tensor& other);
  Tensor(Tensor&& other) noexcept;
  Tensor& operator=(Tensor&& other) noexcept;
  ~Tensor() = default;

  int n() const { return n_; }
  int c() const { return c_; }
  int h() const { return h_; }
  int w() const { return w_; }
  /// Number of elements, n*c*h*w.
  size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  /// Elements of one (n, c) plane, h*w.
  size_t plane_size() const { return size_t(h_) * size_t(w_); }

  float* data() { return data_.get(); }
  const float* data() const { return data_.get(); }
  /// Start of plane (n, c).
  float* plane(int n, int c) { return data_.get() + (size_t(n) * c_ + c) * plane_size(); }
  const float* plane(int n, int c) const { return data_.get() + (size_t(n) * c_ + c) * plane_size(); }
  float& at(int n, int c, int y, int x) { return plane(n, c)[size_t(y) * w_ + x]; }
  float at(int n, int c, int y, int x) const { return plane(n, c)[size_t(y) * w_ + x]; }

  bool same_shape(const Tensor& o) const { return n_ == o.n_ && c_ == o.c_ && h_ == o.h_ && w_ == o.w_; }
  /// "(n, c, h, w)" for error messages.
  std::string shape_string() const;

  void fill(float value);
  void zero() { fill(0.0f); }
  /// Reinterprets the same elements under a new shape of equal size (throws otherwise).
  void reshape(int n, int c, int h, int w);

 private:
  struct AlignedFree { void operator()(float* p) const; };
  int n_ = 0, c_ = 0, h_ = 0, w_ = 0;
  size_t size_ = 0;
  std::unique_ptr<float[], AlignedFree> data_;
};

/// Throws std::invalid_argument "<what>: expected shape A, got B" unless a and b have equal shapes.
void check_same_shape(const Tensor& a, const Tensor& b, const char* what);

}  // namespace st
