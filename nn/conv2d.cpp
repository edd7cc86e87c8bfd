// SPDX-License-Identifier: MIT
// Two implementations behind one layer:
// - stride 1 (every generator layer, the discriminator's last two): the AVX-512 direct kernels
//   of conv_kernel.h for the output, the weight gradient and the input gradient (a stride-1
//   convolution of the padded output gradient with the flipped, transposed kernel); 1x1 layers
//   go backward through pointwise_chain_backward (one pass per run of pixels);
// - stride > 1 (the discriminator's first two layers): im2col per task (image, block of output
//   rows) and Eigen GEMMs, with a col2im scatter for the input gradient.
// Task boundaries depend only on the shapes, so results do not depend on the thread count.
#include "nn/conv2d.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "nn/conv_kernel.h"
#include "nn/gemm.h"
#include "nn/parallel.h"
#include "nn/pointwise_chain.h"

namespace st {

const char* padding_name(Padding p) { return p == Padding::Valid ? "valid" : "same"; }

Padding parse_padding(const std::string& s) {
  if (s == "valid") return Padding::Valid;
  if (s == "same") return Padding::Same;
  throw std::invalid_argument("unknown padding '" + s + "' (expected valid or same)");
}

namespace {

// About this many output pixels per task: big enough for efficient GEMMs, small enough that the
// column buffer (Cin*k*k x pixels) stays in L2 for the 3x3 layers.
constexpr int kTargetPixelsPerTask = 2048;

struct ConvGeometry {
  int H, W, Ho, Wo, pad_top, pad_left;
  bool direct;          // 1x1, stride 1: no im2col
  int rows_per_task;    // output rows per task (im2col path)
  size_t pixels_per_task;  // output pixels per task (direct path)
  int tasks_per_image;

  size_t out_pixels() const { return size_t(Ho) * Wo; }
  // Output pixel range [begin, end) of task t of an image.
  void range(int t, size_t& begin, size_t& end) const {
    if (direct) {
      begin = size_t(t) * pixels_per_task;
      end = std::min(out_pixels(), begin + pixels_per_task);
    } else {
      begin = size_t(t) * rows_per_task * Wo;
      end = std::min(out_pixels(), begin + size_t(rows_per_task) * Wo);
    }
  }
};

ConvGeometry geometry(const Conv2dConfig& c, int H, int W) {
  ConvGeometry g{};
  g.H = H;
  g.W = W;
  const int span = c.dilation * (c.kernel - 1) + 1;
  if (c.padding == Padding::Valid) {
    if (H < span || W < span)
      throw std::invalid_argument("conv2d: input " + std::to_string(H) + "x" + std::to_string(W) +
                                  " is smaller than the kernel span " + std::to_string(span) + " (valid padding)");
    g.Ho = (H - span) / c.stride + 1;
    g.Wo = (W - span) / c.stride + 1;
  } else {
    g.Ho = (H + c.stride - 1) / c.stride;
    g.Wo = (W + c.stride - 1) / c.stride;
    g.pad_top = std::max((g.Ho - 1) * c.stride + span - H, 0) / 2;
    g.pad_left = std::max((g.Wo - 1) * c.stride + span - W, 0) / 2;
  }
  g.direct = c.kernel == 1 && c.stride == 1;
  if (g.direct) {
    g.pixels_per_task = kernel::kPointwiseTaskPixels;
    g.tasks_per_image = int((g.out_pixels() + g.pixels_per_task - 1) / g.pixels_per_task);
  } else {
    // Tasks two apart must touch disjoint input rows, so the backward scatter can run the even
    // and then the odd tasks in parallel: rows_per_task * stride >= span.
    int min_rows = (span + c.stride - 1) / c.stride;
    g.rows_per_task = std::max(min_rows, std::max(1, kTargetPixelsPerTask / std::max(1, g.Wo)));
    g.rows_per_task = std::min(g.rows_per_task, g.Ho);
    g.tasks_per_image = (g.Ho + g.rows_per_task - 1) / g.rows_per_task;
  }
  if (g.Ho <= 0 || g.Wo <= 0) g.tasks_per_image = 0;
  return g;
}

using kernel::sum_floats;

std::vector<float>& thread_buffer(int which, size_t size) {
  thread_local std::vector<float> buffers[2];
  if (buffers[which].size() < size) buffers[which].resize(size);
  return buffers[which];
}

// Receptive-field columns of output rows [row0, row1) of one image: col row (ci*k + ky)*k + kx,
// column (r - row0)*Wo + x. Zeros where the field leaves the image.
void im2col(const Conv2dConfig& c, const ConvGeometry& g, const float* image, int row0, int row1, float* col) {
  const int k = c.kernel, s = c.stride, d = c.dilation;
  const size_t len = size_t(row1 - row0) * g.Wo;
  for (int ci = 0; ci < c.in_channels; ++ci) {
    const float* plane = image + size_t(ci) * g.H * g.W;
    for (int ky = 0; ky < k; ++ky)
      for (int kx = 0; kx < k; ++kx) {
        float* dst_row = col + (size_t(ci * k + ky) * k + kx) * len;
        const int ix0 = kx * d - g.pad_left;
        for (int r = row0; r < row1; ++r) {
          float* dst = dst_row + size_t(r - row0) * g.Wo;
          const int iy = r * s + ky * d - g.pad_top;
          if (iy < 0 || iy >= g.H) {
            std::memset(dst, 0, sizeof(float) * g.Wo);
            continue;
          }
          const float* src = plane + size_t(iy) * g.W;
          if (s == 1) {
            int x_lo = std::clamp(-ix0, 0, g.Wo), x_hi = std::clamp(g.W - ix0, x_lo, g.Wo);
            std::fill(dst, dst + x_lo, 0.0f);
            std::memcpy(dst + x_lo, src + ix0 + x_lo, sizeof(float) * (x_hi - x_lo));
            std::fill(dst + x_hi, dst + g.Wo, 0.0f);
          } else {
            for (int x = 0; x < g.Wo; ++x) {
              int ix = x * s + ix0;
              dst[x] = (ix >= 0 && ix < g.W) ? src[ix] : 0.0f;
            }
          }
        }
      }
  }
}

// Adjoint of im2col: adds the columns back onto the image gradient.
void col2im_add(const Conv2dConfig& c, const ConvGeometry& g, const float* col, int row0, int row1, float* image) {
  const int k = c.kernel, s = c.stride, d = c.dilation;
  const size_t len = size_t(row1 - row0) * g.Wo;
  for (int ci = 0; ci < c.in_channels; ++ci) {
    float* plane = image + size_t(ci) * g.H * g.W;
    for (int ky = 0; ky < k; ++ky)
      for (int kx = 0; kx < k; ++kx) {
        const float* src_row = col + (size_t(ci * k + ky) * k + kx) * len;
        const int ix0 = kx * d - g.pad_left;
        for (int r = row0; r < row1; ++r) {
          const int iy = r * s + ky * d - g.pad_top;
          if (iy < 0 || iy >= g.H) continue;
          const float* src = src_row + size_t(r - row0) * g.Wo;
          float* dst = plane + size_t(iy) * g.W;
          for (int x = 0; x < g.Wo; ++x) {
            int ix = x * s + ix0;
            if (ix >= 0 && ix < g.W) dst[ix] += src[x];
          }
        }
      }
  }
}

}  // namespace

Conv2d::Conv2d(const Conv2dConfig& config, const std::string& name) : config_(config) {
  const auto& c = config;
  if (c.in_channels <= 0 || c.out_channels <= 0 || c.kernel <= 0 || c.stride <= 0 || c.dilation <= 0)
    throw std::invalid_argument("conv2d '" + name + "': channels, kernel, stride and dilation must be positive");
  if (c.leaky_slope <= 0 || c.leaky_slope >= 1)
    throw std::invalid_argument("conv2d '" + name + "': leaky slope must be in (0, 1)");
  weight_ = std::make_unique<Parameter>(name + ".weight", c.out_channels, c.in_channels, c.kernel, c.kernel);
  if (c.bias) bias_ = std::make_unique<Parameter>(name + ".bias", 1, c.out_channels, 1, 1);
}

std::string Conv2d::describe() const {
  const auto& c = config_;
  return "conv2d " + std::to_string(c.in_channels) + "->" + std::to_string(c.out_channels) + " k" +
         std::to_string(c.kernel) + " s" + std::to_string(c.stride) + " d" + std::to_string(c.dilation) + " " +
         padding_name(c.padding) + (c.bias ? " bias" : "") +
         (c.leaky_relu ? " lrelu" + std::to_string(c.leaky_slope).substr(0, 4) : "");
}

void Conv2d::output_shape(int& n, int& c, int& h, int& w) const {
  if (c != config_.in_channels)
    throw std::invalid_argument("conv2d: expected " + std::to_string(config_.in_channels) + " input channels, got " +
                                std::to_string(c));
  ConvGeometry g = geometry(config_, h, w);
  (void)n;
  c = config_.out_channels;
  h = g.Ho;
  w = g.Wo;
}

double Conv2d::forward_macs(int n, int h, int w) const {
  ConvGeometry g = geometry(config_, h, w);
  return double(n) * g.Ho * g.Wo * config_.out_channels * config_.in_channels * config_.kernel * config_.kernel;
}

std::vector<Parameter*> Conv2d::parameters() {
  if (bias_) return {weight_.get(), bias_.get()};
  return {weight_.get()};
}

namespace {

// Stride-1 convolution of all images with the AVX-512 direct kernel: "same" inputs are padded
// into a scratch tensor first, so the kernel always sees a valid convolution.
struct PaddedInput {
  Tensor storage;  // empty when the input is used as it is
  const float* data;
  int h, w;
};

// The input as a valid convolution sees it: "same" inputs copied into a zero-bordered tensor.
PaddedInput padded_input(const Conv2dConfig& c, const ConvGeometry& g, const Tensor& x) {
  const int span = c.dilation * (c.kernel - 1) + 1;
  PaddedInput p{Tensor(), x.data(), g.H, g.W};
  if (c.padding == Padding::Same && span > 1) {
    p.h = g.Ho + span - 1;
    // Row pitch rounded up to 16 floats (zero columns the kernels never read): rows then start
    // on a cache line, so the kx = 0 taps load without line splits.
    p.w = (g.Wo + span - 1 + 15) / 16 * 16;
    p.storage = Tensor::uninitialized(x.n(), x.c(), p.h, p.w);  // pad_planes writes every element
    parallel_for(size_t(x.n()) * x.c(), [&](size_t plane) {
      kernel::pad_planes(x.data() + plane * x.plane_size(), 1, g.H, g.W, p.storage.data() + plane * p.storage.plane_size(),
                         p.h, p.w, g.pad_top, g.pad_left);
    });
    p.data = p.storage.data();
  }
  return p;
}

std::vector<int> tap_offsets(const Conv2dConfig& c, int row_stride) {
  std::vector<int> taps(size_t(c.kernel) * c.kernel);
  for (int ky = 0; ky < c.kernel; ++ky)
    for (int kx = 0; kx < c.kernel; ++kx) taps[ky * c.kernel + kx] = ky * c.dilation * row_stride + kx * c.dilation;
  return taps;
}

void direct_forward(const Conv2dConfig& c, const ConvGeometry& g, const Tensor& x, const float* weights,
                    const float* bias, bool leaky, Tensor& y) {
  const int k = c.kernel;
  const int taps_count = k * k;
  const PaddedInput in = padded_input(c, g, x);
  const float* input = in.data;
  const int hp = in.h, wp = in.w;
  const std::vector<int> taps = tap_offsets(c, wp);
  const std::vector<float> packed = kernel::pack_weights(weights, c.out_channels, c.in_channels, taps_count);
  kernel::DirectConv dc;
  dc.in_plane = size_t(hp) * wp;
  dc.in_channels = c.in_channels;
  dc.taps = taps.data();
  dc.tap_count = taps_count;
  dc.packed = packed.data();
  dc.out_channels = c.out_channels;
  dc.out_plane = g.out_pixels();
  dc.bias = bias;
  dc.leaky = leaky;
  dc.slope = c.leaky_slope;
  const size_t in_image = size_t(c.in_channels) * dc.in_plane;
  if (k == 1) {
    // Planes are contiguous: each task is one flat run of pixels.
    parallel_for(size_t(x.n()) * g.tasks_per_image, [&](size_t task) {
      const int n = int(task / g.tasks_per_image), t = int(task % g.tasks_per_image);
      size_t p0, p1;
      g.range(t, p0, p1);
      kernel::DirectConv local = dc;
      local.input = input + n * in_image + p0;
      local.output = y.plane(n, 0) + p0;
      local.width = int(p1 - p0);
      kernel::direct_conv_rows(local, 0, 1);
    });
    return;
  }
  dc.in_row = size_t(wp);
  dc.out_row = size_t(g.Wo);
  dc.width = g.Wo;
  dc.row_step = c.dilation;
  // Bands of rows, so that a band's input rows are reused from L2 (see row_step); the band
  // height depends only on the shapes, and every output pixel is computed the same way
  // whatever the band, so the result does not depend on it.
  const int band = std::min(g.Ho, std::max(16, 4 * c.dilation));
  const int bands = (g.Ho + band - 1) / band;
  parallel_for(size_t(x.n()) * bands, [&](size_t task) {
    const int n = int(task / bands), t = int(task % bands);
    const int r0 = t * band, r1 = std::min(g.Ho, r0 + band);
    kernel::DirectConv local = dc;
    local.input = input + n * in_image;
    local.output = y.plane(n, 0);
    kernel::direct_conv_rows(local, r0, r1);
  });
}

}  // namespace

Tensor Conv2d::forward(const Tensor& x, bool /*training*/) {
  const auto& c = config_;
  if (x.c() != c.in_channels)
    throw std::invalid_argument("conv2d " + describe() + ": input " + x.shape_string() + " has wrong channel count");
  const ConvGeometry g = geometry(c, x.h(), x.w());
  const float* bias = bias_ ? bias_->value.data() : nullptr;
  if (c.stride == 1) {
    Tensor y = Tensor::uninitialized(x.n(), c.out_channels, g.Ho, g.Wo);  // every pixel is stored
    direct_forward(c, g, x, weight_->value.data(), bias, c.leaky_relu, y);
    return y;
  }
  Tensor y(x.n(), c.out_channels, g.Ho, g.Wo);
  const int kk = c.in_channels * c.kernel * c.kernel;
  const gemm::ConstView weight(weight_->value.data(), c.out_channels, kk, kk);
  const size_t in_plane = size_t(g.H) * g.W, out_plane = g.out_pixels();

  parallel_for(size_t(x.n()) * g.tasks_per_image, [&](size_t task) {
    const int n = int(task / g.tasks_per_image), t = int(task % g.tasks_per_image);
    size_t p0, p1;
    g.range(t, p0, p1);
    const int len = int(p1 - p0);
    gemm::View out{y.plane(n, 0) + p0, c.out_channels, len, out_plane};
    if (g.direct) {
      gemm::multiply(weight, gemm::ConstView(x.plane(n, 0) + p0, c.in_channels, len, in_plane), out, false);
    } else {
      std::vector<float>& col = thread_buffer(0, size_t(kk) * len);
      im2col(c, g, x.plane(n, 0), int(p0 / g.Wo), int(p1 / g.Wo), col.data());
      gemm::multiply(weight, gemm::ConstView(col.data(), kk, len, size_t(len)), out, false);
    }
    if (bias || c.leaky_relu) {
      for (int co = 0; co < c.out_channels; ++co) {
        float* row = out.data + size_t(co) * out_plane;
        const float b = bias ? bias[co] : 0.0f;
        if (c.leaky_relu) {
          const float slope = c.leaky_slope;
          for (int i = 0; i < len; ++i) {
            float v = row[i] + b;
            row[i] = v > 0 ? v : v * slope;
          }
        } else {
          for (int i = 0; i < len; ++i) row[i] += b;
        }
      }
    }
  });
  return y;
}

Tensor Conv2d::backward(const Tensor& x, const Tensor& y, const Tensor& grad_y, bool need_grad_x) {
  const auto& c = config_;
  check_same_shape(y, grad_y, "conv2d backward: output gradient");
  const ConvGeometry g = geometry(c, x.h(), x.w());
  // 1x1 stride 1: everything in one pass per run of pixels (a run of one layer).
  if (c.stride == 1 && g.direct) return pointwise_chain_backward({this}, {&x, &y}, grad_y, need_grad_x);
  const int kk = c.in_channels * c.kernel * c.kernel;
  const size_t in_plane = size_t(g.H) * g.W, out_plane = g.out_pixels();
  // Stride-1 k>1 weight gradients in tasks of at most about 4096 output pixels, of equal row
  // counts (96 rows: 3 x 32, not 42 + 42 + 12): few partial sums to reduce, tasks that balance
  // over two threads. Depends on the shapes only.
  ConvGeometry wgeo = g;
  if (c.stride == 1 && g.Wo > 0) {
    const int most = std::min(g.Ho, std::max(1, 4096 / g.Wo));
    const int count = (g.Ho + most - 1) / most;
    wgeo.rows_per_task = (g.Ho + count - 1) / count;
    wgeo.tasks_per_image = (g.Ho + wgeo.rows_per_task - 1) / wgeo.rows_per_task;
  }
  const size_t tasks = size_t(x.n()) * wgeo.tasks_per_image;

  // Gradient before the activation: leaky ReLU's derivative from the sign of its output.
  // Stride-1 layers (k > 1 here) need it zero-bordered for the input gradient (see below): it
  // is written into the border directly, and the weight gradient reads it there. Strided
  // layers get it in its own tensor, or use grad_y itself without an activation (no copy).
  const int span = c.dilation * (c.kernel - 1) + 1;
  const bool pad_gradient = c.stride == 1 && span > 1;
  Tensor padded;  // (N, Cout, H + span - 1, W + span - 1), the gradient at (pad_y, pad_x)
  const int pad_y = span - 1 - g.pad_top, pad_x = span - 1 - g.pad_left;
  if (pad_gradient) {
    padded = Tensor::uninitialized(grad_y.n(), grad_y.c(), x.h() + span - 1, x.w() + span - 1);
    parallel_for(size_t(padded.n()) * padded.c(), [&](size_t plane) {
      float* dst = padded.data() + plane * padded.plane_size();
      if (c.leaky_relu)
        kernel::leaky_backward_padded(grad_y.data() + plane * out_plane, y.data() + plane * out_plane, c.leaky_slope,
                                      g.Ho, g.Wo, dst, padded.h(), padded.w(), pad_y, pad_x);
      else
        kernel::pad_planes(grad_y.data() + plane * out_plane, 1, g.Ho, g.Wo, dst, padded.h(), padded.w(), pad_y, pad_x);
    });
  }
  Tensor masked = c.leaky_relu && !pad_gradient
                      ? Tensor::uninitialized(grad_y.n(), grad_y.c(), grad_y.h(), grad_y.w())
                      : Tensor();
  const Tensor& pre = masked.empty() ? grad_y : masked;
  if (!masked.empty()) {
    const float slope = c.leaky_slope;
    parallel_for(size_t(masked.n()) * masked.c(), [&](size_t plane) {
      kernel::leaky_backward(grad_y.data() + plane * out_plane, y.data() + plane * out_plane, slope, out_plane,
                             masked.data() + plane * out_plane);
    });
  }

  // Weight and bias gradients: one partial per task, summed in task order.
  const size_t wsize = size_t(c.out_channels) * kk;
  std::vector<float> weight_partials(tasks * wsize);
  std::vector<double> bias_partials(bias_ ? tasks * c.out_channels : 0);
  if (c.stride == 1) {
    const PaddedInput in = padded_input(c, g, x);
    const std::vector<int> taps = tap_offsets(c, in.w);
    kernel::WeightGrad wg;
    wg.grad_plane = padded.plane_size();
    wg.grad_row = size_t(padded.w());
    wg.in_plane = size_t(in.h) * in.w;
    wg.in_row = size_t(in.w);
    wg.in_channels = c.in_channels;
    wg.taps = taps.data();
    wg.tap_count = int(taps.size());
    wg.out_channels = c.out_channels;
    const size_t in_image = size_t(c.in_channels) * wg.in_plane;
    parallel_for(tasks, [&](size_t task) {
      const int n = int(task / wgeo.tasks_per_image), t = int(task % wgeo.tasks_per_image);
      size_t p0, p1;
      wgeo.range(t, p0, p1);
      // Output rows r0..r1; stride 1 with k > 1 always has the zero-bordered gradient.
      const int r0 = int(p0 / g.Wo), r1 = int(p1 / g.Wo);
      kernel::WeightGrad local = wg;
      local.grad = padded.plane(n, 0) + size_t(pad_y) * padded.w() + pad_x;
      local.input = in.data + n * in_image;
      local.width = g.Wo;
      kernel::weight_grad_rows(local, r0, r1, weight_partials.data() + task * wsize);
      if (bias_) {
        for (int co = 0; co < c.out_channels; ++co) {
          double sum = 0;  // row by row through the border
          for (int r = r0; r < r1; ++r)
            sum += sum_floats(local.grad + co * local.grad_plane + r * local.grad_row, size_t(g.Wo));
          bias_partials[task * c.out_channels + co] = sum;
        }
      }
    });
  } else {
    parallel_for(tasks, [&](size_t task) {
      const int n = int(task / g.tasks_per_image), t = int(task % g.tasks_per_image);
      size_t p0, p1;
      g.range(t, p0, p1);
      const int len = int(p1 - p0);
      const gemm::ConstView gout(pre.plane(n, 0) + p0, c.out_channels, len, out_plane);
      gemm::View dw{weight_partials.data() + task * wsize, c.out_channels, kk, size_t(kk)};
      if (g.direct) {
        gemm::multiply_a_bt(gout, gemm::ConstView(x.plane(n, 0) + p0, c.in_channels, len, in_plane), dw, false);
      } else {
        std::vector<float>& col = thread_buffer(0, size_t(kk) * len);
        im2col(c, g, x.plane(n, 0), int(p0 / g.Wo), int(p1 / g.Wo), col.data());
        gemm::multiply_a_bt(gout, gemm::ConstView(col.data(), kk, len, size_t(len)), dw, false);
      }
      if (bias_) {
        for (int co = 0; co < c.out_channels; ++co) {
          bias_partials[task * c.out_channels + co] = sum_floats(gout.data + size_t(co) * out_plane, size_t(len));
        }
      }
    });
  }
  {
    kernel::add_partials(weight_partials.data(), tasks, wsize, weight_->grad.data());
    if (bias_) {
      float* db = bias_->grad.data();
      for (int co = 0; co < c.out_channels; ++co) {
        double sum = 0;
        for (size_t task = 0; task < tasks; ++task) sum += bias_partials[task * c.out_channels + co];
        db[co] += float(sum);
      }
    }
  }
  weight_partials = {};
  if (!need_grad_x) return Tensor();

  if (c.stride == 1) {
    // dL/dx is the "full" correlation of the gradient with the flipped, transposed kernel: a
    // valid stride-1 convolution of the gradient padded by span-1-pad, run by the same kernel.
    const int k = c.kernel, taps = k * k;
    Tensor flipped(c.in_channels, c.out_channels, k, k);
    const Tensor& w = weight_->value;
    for (int co = 0; co < c.out_channels; ++co)
      for (int ci = 0; ci < c.in_channels; ++ci)
        for (int t = 0; t < taps; ++t) flipped.data()[(size_t(ci) * c.out_channels + co) * taps + (taps - 1 - t)] =
            w.data()[(size_t(co) * c.in_channels + ci) * taps + t];
    Conv2dConfig transposed;
    transposed.in_channels = c.out_channels;
    transposed.out_channels = c.in_channels;
    transposed.kernel = k;
    transposed.dilation = c.dilation;
    transposed.padding = Padding::Valid;
    const Tensor& source = pad_gradient ? padded : pre;
    const ConvGeometry tg = geometry(transposed, source.h(), source.w());
    Tensor grad_x = Tensor::uninitialized(x.n(), x.c(), x.h(), x.w());
    direct_forward(transposed, tg, source, flipped.data(), nullptr, false, grad_x);
    return grad_x;
  }
  Tensor grad_x(x.n(), x.c(), x.h(), x.w());
  const gemm::ConstView weight(weight_->value.data(), c.out_channels, kk, kk);
  if (g.direct) {
    parallel_for(tasks, [&](size_t task) {
      const int n = int(task / g.tasks_per_image), t = int(task % g.tasks_per_image);
      size_t p0, p1;
      g.range(t, p0, p1);
      const int len = int(p1 - p0);
      gemm::multiply_at_b(weight, gemm::ConstView(pre.plane(n, 0) + p0, c.out_channels, len, out_plane),
                          gemm::View{grad_x.plane(n, 0) + p0, c.in_channels, len, in_plane}, false);
    });
    return grad_x;
  }
  // Neighbouring tasks scatter onto overlapping input rows: run even tasks, then odd ones.
  const int half = (g.tasks_per_image + 1) / 2;
  for (int parity = 0; parity < 2; ++parity) {
    parallel_for(size_t(x.n()) * half, [&](size_t job) {
      const int n = int(job / half), t = int(job % half) * 2 + parity;
      if (t >= g.tasks_per_image) return;
      size_t p0, p1;
      g.range(t, p0, p1);
      const int len = int(p1 - p0);
      std::vector<float>& dcol = thread_buffer(1, size_t(kk) * len);
      gemm::multiply_at_b(weight, gemm::ConstView(pre.plane(n, 0) + p0, c.out_channels, len, out_plane),
                          gemm::View{dcol.data(), kk, len, size_t(len)}, false);
      col2im_add(c, g, dcol.data(), int(p0 / g.Wo), int(p1 / g.Wo), grad_x.plane(n, 0));
    });
  }
  return grad_x;
}

}  // namespace st
