// SPDX-License-Identifier: MIT
#include "nn/bf16_net.h"

#include <algorithm>
#include <stdexcept>

#include "nn/banded_inference.h"
#include "nn/block_cache.h"
#include "nn/conv_kernel.h"
#include "nn/conv_kernel_bf16.h"
#include "nn/parallel.h"

namespace st {

namespace {

// An activation over whole images: B images of fp32 planes or of paired bf16 planes
// (conv_kernel_bf16.h), `plane` elements apart, rows `pitch` elements apart (>= w: a padded
// input's rows start on a cache line). A view: the storage is the input tensor, the output
// tensor or a Buffer.
struct Image {
  int n = 0, channels = 0, h = 0, w = 0, pitch = 0;
  size_t plane = 0;
  float* floats = nullptr;
  uint32_t* pairs = nullptr;
  int planes() const { return pairs ? kernel::channel_pairs(channels) : channels; }
  size_t size() const { return size_t(n) * planes() * plane; }
  float* float_plane(int b, int c) const { return floats + (size_t(b) * planes() + c) * plane; }
  uint32_t* pair(int b, int p) const { return pairs + (size_t(b) * planes() + p) * plane; }
};

// Plane length for h x pitch elements: rounded up to 4 KB, plus one cache line. Planes a
// multiple of 4 KB apart put every channel's line of a tile in the same L1 set, and the 6
// channel blocks of a tile would re-read them from L2.
constexpr size_t spread_plane(size_t elements) { return (elements + 1023) / 1024 * 1024 + 16; }

// Words left uninitialised (every one is written before it is read), from the block cache of
// 2 MB pages that tensors use (block_cache.h): a fresh zeroed buffer per layer would fault its
// pages in again. infer() alternates two of these.
class Buffer {
 public:
  Buffer() = default;
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;
  ~Buffer() { memory::release(reinterpret_cast<float*>(words_)); }
  uint32_t* get(size_t n) {
    if (size_ < n) {
      memory::release(reinterpret_cast<float*>(words_));
      words_ = nullptr;
      words_ = reinterpret_cast<uint32_t*>(memory::allocate(n * sizeof(uint32_t)));
      size_ = n;
    }
    return words_;
  }

 private:
  uint32_t* words_ = nullptr;
  size_t size_ = 0;
};

// A layer's input or output over a run of pixels: fp32 or paired planes, `plane` elements apart.
struct Planes {
  const float* floats = nullptr;
  const uint32_t* pairs = nullptr;
  size_t plane = 0;
};

}  // namespace

const char* precision_name(Precision p) {
  switch (p) {
    case Precision::Auto: return "auto";
    case Precision::Fp32: return "fp32";
    case Precision::Bf16: return "bf16";
  }
  return "?";
}

Precision parse_precision(const std::string& s) {
  if (s == "auto") return Precision::Auto;
  if (s == "fp32") return Precision::Fp32;
  if (s == "bf16") return Precision::Bf16;
  throw std::invalid_argument("precision '" + s + "': expected auto, fp32 or bf16");
}

std::string Bf16DenoiseNet::unsupported_reason(const DenoiseNetConfig& config) {
  if (!kernel::bf16_available())
    return "this CPU has no AVX-512 BF16 (or SHADETRACE_SIMD=generic forces the generic kernels)";
  if (config.late_channels && config.first_width % 2)
    return "the late planes of a temporal model join an odd first width (" + std::to_string(config.first_width) + ")";
  return "";
}

bool Bf16DenoiseNet::supports(const DenoiseNetConfig& config) { return unsupported_reason(config).empty(); }

Precision resolve_precision(Precision requested, const DenoiseNetConfig& config) {
  if (requested == Precision::Fp32) return Precision::Fp32;
  const std::string why = Bf16DenoiseNet::unsupported_reason(config);
  if (why.empty()) return Precision::Bf16;
  if (requested == Precision::Bf16) throw std::invalid_argument("bf16 inference is not available: " + why);
  return Precision::Fp32;
}

Bf16DenoiseNet::Bf16DenoiseNet(const DenoiseNet& net, std::vector<int> fp32_layers, bool winograd)
    : config_(net.config()) {
  const std::string why = unsupported_reason(config_);
  if (!why.empty()) throw std::invalid_argument("bf16 inference is not available: " + why);
  for (size_t i = 0; i < net.layers().size(); ++i) {
    const auto& conv = static_cast<const Conv2d&>(net.layers().layer(i));
    const Conv2dConfig& c = conv.config();
    if (c.stride != 1) throw std::invalid_argument("Bf16DenoiseNet: layer " + conv.describe() + " has a stride");
    Layer l;
    l.config = c;
    l.fp32 = std::find(fp32_layers.begin(), fp32_layers.end(), int(i)) != fp32_layers.end();
    if (l.fp32 && c.kernel != 1)
      throw std::invalid_argument("Bf16DenoiseNet: layer " + std::to_string(i + 1) + " (" + conv.describe() +
                                  ") cannot run in fp32: only 1x1 layers can");
    const int taps = c.kernel * c.kernel;
    if (l.fp32)
      l.packed_fp32 = kernel::pack_weights(conv.weight().value.data(), c.out_channels, c.in_channels, taps);
    else
      l.packed = kernel::pack_weights_bf16(conv.weight().value.data(), c.out_channels, c.in_channels, taps);
    if (conv.bias()) l.bias.assign(conv.bias()->value.data(), conv.bias()->value.data() + c.out_channels);
    layers_.push_back(std::move(l));
  }
  if (winograd)
    for (size_t i = 0; i < layers_.size(); ++i) {
      Layer& l = layers_[i];
      if (l.config.kernel == 3)
        l.winograd = kernel::pack_winograd_weights_bf16(
            static_cast<const Conv2d&>(net.layers().layer(i)).weight().value.data(), l.config.out_channels,
            l.config.in_channels);
    }
}

namespace {

// A DirectConvBf16 of `layer` without its input, output and width.
kernel::DirectConvBf16 conv_of(const Conv2dConfig& c, const std::vector<uint32_t>& packed, const std::vector<float>& bias) {
  kernel::DirectConvBf16 dc;
  dc.in_channels = c.in_channels;
  dc.packed = packed.data();
  dc.out_channels = c.out_channels;
  dc.bias = bias.empty() ? nullptr : bias.data();
  dc.leaky = c.leaky_relu;
  dc.slope = c.leaky_slope;
  return dc;
}

}  // namespace

std::vector<int> Bf16DenoiseNet::default_fp32_layers(const DenoiseNet& net) {
  std::vector<int> layers;
  for (int i = int(net.layers().size()); i-- > 0 && layers.size() < 2;) {
    if (static_cast<const Conv2d&>(net.layers().layer(size_t(i))).config().kernel != 1) break;
    layers.insert(layers.begin(), i);
  }
  return layers;
}

namespace {

// One 1x1 layer over `len` pixels, in bf16 or (fp32_weights given) fp32.
void pointwise(const Conv2dConfig& c, const std::vector<uint32_t>& packed, const std::vector<float>& fp32_weights,
               const std::vector<float>& bias, const Planes& in, float* out_floats, uint32_t* out_pairs,
               size_t out_plane, int len) {
  static constexpr int kCentre = 0;  // the one tap of a 1x1 layer
  if (!fp32_weights.empty()) {
    kernel::DirectConv dc;
    dc.input = in.floats;
    dc.in_plane = in.plane;
    dc.in_channels = c.in_channels;
    dc.taps = &kCentre;
    dc.tap_count = 1;
    dc.packed = fp32_weights.data();
    dc.out_channels = c.out_channels;
    dc.output = out_floats;
    dc.out_plane = out_plane;
    dc.width = len;
    dc.bias = bias.empty() ? nullptr : bias.data();
    dc.leaky = c.leaky_relu;
    dc.slope = c.leaky_slope;
    kernel::direct_conv_rows(dc, 0, 1);
    return;
  }
  kernel::DirectConvBf16 dc = conv_of(c, packed, bias);
  dc.floats = in.floats;
  dc.pairs = in.pairs;
  dc.in_plane = in.plane;
  dc.taps = &kCentre;
  dc.tap_count = 1;
  dc.out_floats = out_floats;
  dc.out_pairs = out_pairs;
  dc.out_plane = out_plane;
  dc.width = len;
  kernel::direct_conv_rows_bf16(dc, 0, 1);
}

}  // namespace

namespace {

constexpr int kWinogradChunk = 256;  // output pixels of a row whose V_i and M_i stay in cache

// Output rows y and y + d of image b of a 3x3 layer of dilation d as Winograd F(2,3) down the
// columns (conv_kernel_bf16.h), pixels [x0, x0 + width) with width <= kWinogradChunk: into
// `out` (fp32 or paired planes `out_plane` apart) at row y's pixel x0, row y + d `row_gap` on.
// `dc` is the layer's direct convolution (for its bias and activation).
void winograd_row_pair(const std::array<std::vector<uint32_t>, 4>& u, const Image& in, int b, int y, int x0,
                       int width, int d, const kernel::DirectConvBf16& dc, float* out_floats, uint32_t* out_pairs,
                       size_t out_plane, size_t row_gap) {
  const int pairs = kernel::channel_pairs(in.channels);
  const size_t v_plane = size_t(kWinogradChunk + 2 * d + 15) / 16 * 16 + 16, v_stride = size_t(pairs) * v_plane;
  const size_t m_plane = kWinogradChunk + 16, m_stride = size_t(dc.out_channels) * m_plane;
  thread_local std::vector<uint32_t> v;
  thread_local std::vector<float> m;
  if (v.size() < 4 * v_stride) v.resize(4 * v_stride);
  if (m.size() < 4 * m_stride) m.resize(4 * m_stride);
  kernel::winograd_input_bf16(in.pair(b, 0) + size_t(y) * in.pitch + x0, in.plane, size_t(d) * in.pitch, pairs,
                              width + 2 * d, v.data(), v_plane, v_stride);
  const int taps[3] = {0, d, 2 * d};
  for (int i = 0; i < 4; ++i) {
    kernel::DirectConvBf16 k;
    k.pairs = v.data() + size_t(i) * v_stride;
    k.in_plane = v_plane;
    k.in_channels = in.channels;
    k.taps = taps;
    k.tap_count = 3;
    k.packed = u[size_t(i)].data();
    k.out_channels = dc.out_channels;
    k.out_floats = m.data() + size_t(i) * m_stride;
    k.out_plane = m_plane;
    k.width = width;
    kernel::direct_conv_rows_bf16(k, 0, 1);
  }
  kernel::WinogradOutputBf16 o;
  o.m = m.data();
  o.m_plane = m_plane;
  o.m_stride = m_stride;
  o.channels = dc.out_channels;
  o.width = width;
  o.bias = dc.bias;
  o.leaky = dc.leaky;
  o.slope = dc.slope;
  o.out_floats = out_floats;
  o.out_pairs = out_pairs;
  o.out_plane = out_plane;
  o.row_gap = row_gap;
  kernel::winograd_output_bf16(o);
}

// Output rows [r0, r1) of image b of a 3x3 layer as Winograd, into `out` (fp32 or paired planes
// `out_plane` apart, rows `out_pitch` apart, row r0 first): tile rows (y, y + d) with y / d
// even; a row whose partner is not in [r0, r1) (r0 must start a tile row) runs through the
// direct kernel `dc`.
void winograd_rows(const std::array<std::vector<uint32_t>, 4>& u, const Image& in, int b, int r0, int r1, int d,
                   const kernel::DirectConvBf16& dc, float* out_floats, uint32_t* out_pairs, size_t out_plane,
                   size_t out_pitch) {
  for (int y = r0; y < r1; ++y) {
    if ((y - r0) / d % 2) continue;  // the second row of a tile row
    const size_t at = size_t(y - r0) * out_pitch;
    if (y + d >= r1) {
      kernel::DirectConvBf16 local = dc;
      local.pairs = in.pair(b, 0) + size_t(y) * in.pitch;
      local.out_floats = out_floats ? out_floats + at : nullptr;
      local.out_pairs = out_pairs ? out_pairs + at : nullptr;
      local.out_plane = out_plane;
      kernel::direct_conv_rows_bf16(local, 0, 1);
      continue;
    }
    for (int x0 = 0; x0 < dc.width; x0 += kWinogradChunk)
      winograd_row_pair(u, in, b, y, x0, std::min(kWinogradChunk, dc.width - x0), d, dc,
                        out_floats ? out_floats + at + x0 : nullptr, out_pairs ? out_pairs + at + x0 : nullptr,
                        out_plane, size_t(d) * out_pitch);
  }
}

}  // namespace

// One inference's state: the buffers its layer outputs alternate between and its steps.
class Bf16DenoiseNet::Pass {
 public:
  static constexpr size_t kRun = 1024;                  // pixels per pass of a 1x1 chain
  static constexpr size_t kPitch = spread_plane(kRun);  // its scratch planes

  Pass(const Bf16DenoiseNet& net, const Tensor* late) : net_(net), late_(late) {}

  // Layer i writes fp32 when it is fp32, when the next layer is, and for the network's output.
  bool writes_floats(size_t i) const {
    const auto& l = net_.layers_;
    return l[i].fp32 || i + 1 == l.size() || l[i + 1].fp32;
  }
  // The first layer after the leading run of 1x1 layers.
  size_t front_end() const {
    size_t j = 0;
    while (j < net_.layers_.size() && net_.layers_[j].config.kernel == 1) ++j;
    return j;
  }
  // Layer i's output over n x h x w: the output tensor, or the buffer its input is not in.
  Image output(size_t i, int n, int h, int w) {
    const auto& l = net_.layers_;
    Image o{n, l[i].config.out_channels, h, w, w, 0, nullptr, nullptr};
    if (i + 1 == l.size()) {
      out_ = Tensor::uninitialized(o.n, o.channels, h, w);
      o.plane = out_.plane_size();
      o.floats = out_.data();
      return o;
    }
    const bool floats = writes_floats(i);
    o.plane = spread_plane(size_t(h) * w);
    uint32_t* storage = buffers_[turn_].get(size_t(o.n) * (floats ? o.channels : kernel::channel_pairs(o.channels)) * o.plane);
    turn_ ^= 1;
    if (floats)
      o.floats = reinterpret_cast<float*>(storage);
    else
      o.pairs = storage;
    return o;
  }
  // 1x1 layers [first, last) over `len` pixels (pixel p0 of image b) from `in`, through the
  // thread's scratch planes, the last into out_floats or out_pairs (planes out_plane apart).
  void chain(size_t first, size_t last, int b, size_t p0, Planes in, int len, float* out_floats, uint32_t* out_pairs,
             size_t out_plane) const;
  // Layers first.. on `a` (their input), to the network's output.
  Tensor run(size_t first, Image a);

 private:
  const Bf16DenoiseNet& net_;
  const Tensor* late_;
  Buffer buffers_[2];
  int turn_ = 0;
  Tensor out_;
};

// 1x1 layers [first, last) over `len` pixels (pixel p0 of image b) from `in`, through the
// thread's scratch planes, the last into out_floats or out_pairs (planes out_plane apart).
void Bf16DenoiseNet::Pass::chain(size_t first, size_t last, int b, size_t p0, Planes in, int len, float* out_floats,
                               uint32_t* out_pairs, size_t out_plane) const {
  const std::vector<Layer>& layers = net_.layers_;
  const DenoiseNetConfig& config = net_.config_;
  int widest = 0;
  for (size_t l = first; l < last; ++l) widest = std::max(widest, layers[l].config.out_channels);
  const bool joins_late = late_ && first == 0;  // layer 1's output is joined to the late planes
  if (joins_late) widest = std::max(widest, config.first_width + config.late_channels);
  thread_local std::vector<uint32_t> scratch[2];  // room for fp32 or pairs
  for (auto& buf : scratch)
    if (buf.size() < size_t(widest) * kPitch) buf.resize(size_t(widest) * kPitch);
  for (int done = 0; done < len; done += int(kRun)) {
    const int n = std::min(int(kRun), len - done);
    Planes from = in;
    if (from.floats) from.floats += done; else from.pairs += done;
    for (size_t l = first; l < last; ++l) {
      const Layer& layer = layers[l];
      const bool to_floats = writes_floats(l);
      float* of = nullptr;
      uint32_t* op = nullptr;
      size_t plane = kPitch;
      uint32_t* buffer = scratch[(l - first) % 2].data();
      if (l + 1 < last) {
        if (to_floats)
          of = reinterpret_cast<float*>(buffer);
        else
          op = buffer;
      } else {
        plane = out_plane;
        if (to_floats)
          of = out_floats + done;
        else
          op = out_pairs + done;
      }
      if (layer.fp32 && !from.floats) throw std::logic_error("Bf16DenoiseNet: an fp32 layer after a bf16 output");
      pointwise(layer.config, layer.packed, layer.packed_fp32, layer.bias, from, of, op, plane, n);
      if (joins_late && l == 0) {  // the late planes follow layer 1's output channels
        const size_t q0 = p0 + size_t(done);
        if (to_floats) {
          for (int k = 0; k < config.late_channels; ++k)
            std::copy_n(late_->plane(b, k) + q0, n, of + size_t(config.first_width + k) * plane);
        } else {  // in pairs: layer 1's width is even (supports())
          const int pairs0 = kernel::channel_pairs(config.first_width);
          for (int p = 0; p < kernel::channel_pairs(config.late_channels); ++p) {
            const float* lo = late_->plane(b, 2 * p) + q0;
            const float* hi = 2 * p + 1 < config.late_channels ? late_->plane(b, 2 * p + 1) + q0 : nullptr;
            uint32_t* d = op + size_t(pairs0 + p) * plane;
            for (int k = 0; k < n; ++k)
              d[k] = kernel::to_bf16(lo[k]) | (hi ? uint32_t(kernel::to_bf16(hi[k])) << 16 : 0u);
          }
        }
      }
      from = to_floats ? Planes{of, nullptr, plane} : Planes{nullptr, op, plane};
    }
  }
}

Tensor Bf16DenoiseNet::Pass::run(size_t first, Image a) {
  const std::vector<Layer>& layers = net_.layers_;
  const size_t count = layers.size();
  for (size_t i = first; i < count;) {
    const Conv2dConfig& c = layers[i].config;
    if (c.kernel == 1) {
      // Layers i..j-1: a run of 1x1 layers, fused per run of pixels through per-thread buffers.
      size_t j = i;
      while (j < count && layers[j].config.kernel == 1) ++j;
      const size_t pixels = size_t(a.h) * a.w;  // 1x1 runs see planes without row padding
      if (a.pitch != a.w) throw std::logic_error("Bf16DenoiseNet: a 1x1 layer on padded rows");
      const Image next = output(j - 1, a.n, a.h, a.w);
      const size_t runs = (pixels + kRun - 1) / kRun;
      parallel_for(size_t(a.n) * runs, [&](size_t task) {
        const int b = int(task / runs);
        const size_t p0 = (task % runs) * kRun;
        const int len = int(std::min(kRun, pixels - p0));
        const Planes in = a.floats ? Planes{a.float_plane(b, 0) + p0, nullptr, a.plane}
                                   : Planes{nullptr, a.pair(b, 0) + p0, a.plane};
        chain(i, j, b, p0, in, len, next.floats ? next.float_plane(b, 0) + p0 : nullptr,
              next.pairs ? next.pair(b, 0) + p0 : nullptr, next.plane);
      });
      a = next;
      i = j;
      continue;
    }
    // A k x k layer (bf16) on paired planes ("same" inputs copied into a zero border first).
    if (!a.pairs) throw std::logic_error("Bf16DenoiseNet: a k x k layer after an fp32 output");
    const int span = c.dilation * (c.kernel - 1) + 1;
    std::vector<uint32_t> padded_words;  // zero: the border
    Image in = a;
    int ho = in.h - span + 1, wo = in.w - span + 1;
    if (c.padding == Padding::Same && span > 1) {
      ho = in.h;
      wo = in.w;
      const int top = (span - 1) / 2, left = (span - 1) / 2;
      in.h = ho + span - 1;
      in.w = wo + span - 1;
      in.pitch = (in.w + 15) / 16 * 16;
      in.plane = spread_plane(size_t(in.h) * in.pitch);
      padded_words.resize(in.size());
      in.pairs = padded_words.data();
      const int pairs = kernel::channel_pairs(in.channels);
      parallel_for(size_t(in.n) * pairs, [&](size_t t) {
        const int b = int(t / pairs), p = int(t % pairs);
        const uint32_t* s = a.pair(b, p);
        uint32_t* d = in.pair(b, p);
        for (int y = 0; y < a.h; ++y)
          std::copy_n(s + size_t(y) * a.pitch, a.w, d + size_t(y + top) * in.pitch + left);
      });
    }
    if (ho <= 0 || wo <= 0)
      throw std::invalid_argument("Bf16DenoiseNet: an activation of " + std::to_string(a.h) + "x" + std::to_string(a.w) + " is smaller than the receptive field");
    std::vector<int> taps(size_t(c.kernel) * c.kernel);
    for (int ky = 0; ky < c.kernel; ++ky)
      for (int kx = 0; kx < c.kernel; ++kx) taps[ky * c.kernel + kx] = ky * c.dilation * in.pitch + kx * c.dilation;
    kernel::DirectConvBf16 dc = conv_of(c, layers[i].packed, layers[i].bias);
    dc.in_plane = in.plane;
    dc.in_row = size_t(in.pitch);
    dc.taps = taps.data();
    dc.tap_count = int(taps.size());
    dc.out_row = size_t(wo);
    dc.width = wo;
    dc.row_step = c.dilation;
    size_t stage = i + 1;  // the 1x1 layers after this one, if they end the network
    while (stage < count && layers[stage].config.kernel == 1) ++stage;
    if (stage == count && i + 1 < count) {
      // The last k x k layer and the output stage after it, fused per band of rows: the
      // output stage reads each band from the thread's cache, and the band never becomes a
      // whole-image activation (the largest, in fp32, and fresh pages in every new process).
      constexpr int kBandRows = 8;
      const bool floats = writes_floats(i);
      const size_t band_plane = spread_plane(size_t(kBandRows) * wo);
      const size_t band_words = size_t(floats ? c.out_channels : kernel::channel_pairs(c.out_channels)) * band_plane;
      out_ = Tensor::uninitialized(in.n, layers[count - 1].config.out_channels, ho, wo);
      const int bands = (ho + kBandRows - 1) / kBandRows;
      parallel_for(size_t(in.n) * bands, [&](size_t task) {
        const int b = int(task / bands), r0 = int(task % bands) * kBandRows, rows = std::min(kBandRows, ho - r0);
        thread_local std::vector<uint32_t> band;
        if (band.size() < band_words) band.resize(band_words);
        float* band_floats = floats ? reinterpret_cast<float*>(band.data()) : nullptr;
        uint32_t* band_pairs = floats ? nullptr : band.data();
        if (!layers[i].winograd[0].empty()) {
          winograd_rows(layers[i].winograd, in, b, r0, r0 + rows, c.dilation, dc, band_floats, band_pairs, band_plane,
                        size_t(wo));
        } else {
          kernel::DirectConvBf16 local = dc;
          local.pairs = in.pair(b, 0) + size_t(r0) * in.pitch;
          local.out_plane = band_plane;
          local.out_floats = band_floats;
          local.out_pairs = band_pairs;
          kernel::direct_conv_rows_bf16(local, 0, rows);
        }
        const Planes from = floats ? Planes{reinterpret_cast<float*>(band.data()), nullptr, band_plane}
                                   : Planes{nullptr, band.data(), band_plane};
        chain(i + 1, count, b, size_t(r0) * wo, from, rows * wo, out_.plane(b, 0) + size_t(r0) * wo, nullptr,
              out_.plane_size());
      });
      break;
    }
    const Image next = output(i, in.n, ho, wo);
    dc.out_plane = next.plane;
    if (!layers[i].winograd[0].empty()) {
      // Blocks of 2d rows: d tile rows each.
      const int d = c.dilation, block = 2 * d, blocks = (ho + block - 1) / block;
      parallel_for(size_t(in.n) * blocks, [&](size_t task) {
        const int b = int(task / blocks), r0 = int(task % blocks) * block, r1 = std::min(ho, r0 + block);
        const size_t at = size_t(r0) * next.pitch;
        winograd_rows(layers[i].winograd, in, b, r0, r1, d, dc, next.floats ? next.float_plane(b, 0) + at : nullptr,
                      next.pairs ? next.pair(b, 0) + at : nullptr, next.plane, size_t(next.pitch));
      });
      a = next;
      ++i;
      continue;
    }
    // Bands of rows as Conv2d's (the result does not depend on them).
    const int band = std::min(ho, std::max(16, 4 * c.dilation));
    const int bands = (ho + band - 1) / band;
    parallel_for(size_t(in.n) * bands, [&](size_t task) {
      const int b = int(task / bands), r0 = int(task % bands) * band, r1 = std::min(ho, r0 + band);
      kernel::DirectConvBf16 local = dc;
      local.pairs = in.pair(b, 0);
      if (next.floats)
        local.out_floats = next.float_plane(b, 0);
      else
        local.out_pairs = next.pair(b, 0);
      kernel::direct_conv_rows_bf16(local, r0, r1);
    });
    a = next;
    ++i;
  }
  return std::move(out_);
}

Tensor Bf16DenoiseNet::infer(const Tensor& x, const Tensor* late) const {
  check_input(x.n(), x.c(), x.h(), x.w(), late);
  Pass pass(*this, late);
  return pass.run(0, Image{x.n(), x.c(), x.h(), x.w(), x.w(), x.plane_size(), const_cast<float*>(x.data()), nullptr});
}

void Bf16DenoiseNet::check_input(int n, int c, int h, int w, const Tensor* late) const {
  const std::string shape = std::to_string(n) + "x" + std::to_string(c) + "x" + std::to_string(h) + "x" + std::to_string(w);
  if (c != config_.input_channels)
    throw std::invalid_argument("Bf16DenoiseNet: input " + shape + " has wrong channel count");
  if (bool(late) != bool(config_.late_channels))
    throw std::invalid_argument(config_.late_channels ? "Bf16DenoiseNet: the late planes are missing"
                                                      : "Bf16DenoiseNet: this network takes no late planes");
  if (late && (late->n() != n || late->c() != config_.late_channels || late->h() != h || late->w() != w))
    throw std::invalid_argument("Bf16DenoiseNet: late planes " + late->shape_string() + " do not fit the input " + shape);
}

namespace {

class Bf16Banded final : public BandedInference {
 public:
  Bf16Banded(const Bf16DenoiseNet& net, int n, int channels, int height, int width, const Tensor* late)
      : pass_(net, late),
        channels_(channels),
        front_end_(pass_.front_end()),
        front_(pass_.output(front_end_ - 1, n, height, width)) {}

  void add_rows(const Tensor& band, int row0) override {
    if (band.n() != front_.n || band.c() != channels_ || band.w() != front_.w || row0 < 0 ||
        row0 + band.h() > front_.h)
      throw std::invalid_argument("banded inference: rows " + std::to_string(row0) + ".. of shape " +
                                  band.shape_string() + " do not fit the input (" + std::to_string(front_.n) + ", " +
                                  std::to_string(channels_) + ", " + std::to_string(front_.h) + ", " +
                                  std::to_string(front_.w) + ")");
    constexpr size_t kRun = Bf16DenoiseNet::Pass::kRun;
    const size_t pixels = band.plane_size(), runs = (pixels + kRun - 1) / kRun;
    parallel_for(size_t(band.n()) * runs, [&](size_t task) {
      const int b = int(task / runs);
      const size_t q = (task % runs) * kRun, p0 = size_t(row0) * front_.w + q;
      const int len = int(std::min(kRun, pixels - q));
      pass_.chain(0, front_end_, b, p0, Planes{band.plane(b, 0) + q, nullptr, band.plane_size()}, len,
                  front_.floats ? front_.float_plane(b, 0) + p0 : nullptr,
                  front_.pairs ? front_.pair(b, 0) + p0 : nullptr, front_.plane);
    });
  }

  Tensor finish() override { return pass_.run(front_end_, front_); }

 private:
  Bf16DenoiseNet::Pass pass_;
  int channels_;
  size_t front_end_;
  Image front_;  // the front layers' output over the whole image
};

}  // namespace

std::unique_ptr<BandedInference> Bf16DenoiseNet::banded(int n, int height, int width, const Tensor* late) const {
  check_input(n, config_.input_channels, height, width, late);
  if (layers_.empty() || layers_[0].config.kernel != 1)
    throw std::invalid_argument("Bf16DenoiseNet: banded inference needs a leading 1x1 layer");
  return std::make_unique<Bf16Banded>(*this, n, config_.input_channels, height, width, late);
}

}  // namespace st
