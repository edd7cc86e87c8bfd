// SPDX-License-Identifier: MIT
#include "nn/model.h"

#include <cmath>
#include <cstdio>
#include <algorithm>
#include <iterator>
#include <sstream>
#include <stdexcept>

#include "nn/concat.h"
#include "nn/conv_kernel.h"
#include "nn/init.h"
#include "nn/parallel.h"
#include "nn/pointwise_chain.h"

namespace st {

namespace {
constexpr int kDilations[5] = {1, 2, 4, 8, 1};

Conv2dConfig conv_config(int in, int out, int kernel, int dilation, Padding padding, bool bias, bool leaky) {
  Conv2dConfig c;
  c.in_channels = in;
  c.out_channels = out;
  c.kernel = kernel;
  c.dilation = dilation;
  c.padding = padding;
  c.bias = bias;
  c.leaky_relu = leaky;
  return c;
}
}  // namespace

DenoiseNet::DenoiseNet(const DenoiseNetConfig& config) : config_(config) {
  const auto& c = config;
  if (c.input_channels <= 0 || c.first_width <= 0 || c.width <= 0 || c.output_channels <= 0)
    throw std::invalid_argument("DenoiseNet: channel counts must be positive");
  if (c.late_channels < 0) throw std::invalid_argument("DenoiseNet: late_channels must not be negative");
  const int w = c.width;
  auto add = [&](const Conv2dConfig& cc, const std::string& name) {
    auto conv = std::make_unique<Conv2d>(cc, name);
    net_.add(std::move(conv));
  };
  add(conv_config(c.input_channels, c.first_width, 1, 1, c.padding, false, false), "layer1");
  for (int i = 0; i < 3; ++i)
    add(conv_config(i == 0 ? c.first_width + c.late_channels : w, w, 1, 1, c.padding, true, true),
        "layer" + std::to_string(2 + i));
  for (int i = 0; i < 5; ++i)
    add(conv_config(w, w, 3, kDilations[i], c.padding, true, true), "layer" + std::to_string(5 + i));
  for (int i = 0; i < 3; ++i) add(conv_config(w, w, 1, 1, c.padding, true, true), "layer" + std::to_string(10 + i));
  add(conv_config(w, c.output_channels, 1, 1, c.padding, true, false), "layer13");

  InitRng rng(c.seed);
  for (size_t i = 0; i < net_.size(); ++i) {
    auto& conv = static_cast<Conv2d&>(net_.layer(i));
    const bool after_late = c.late_channels > 0 && c.late_layers_xavier && i >= 1 && i <= 3;
    if (c.init == InitScheme::Xavier || i == net_.size() - 1 || after_late)
      xavier_uniform_init(conv, rng);
    else if (i == 0)
      passthrough_init(conv, c.colour_inputs.data(), int(c.colour_inputs.size()));
    else
      identity_init(conv);
  }
}

namespace {

// Consecutive 1x1 layers [first, last] applied per run of pixels, so that each layer reads its
// input run from L2, where the previous layer of the chain has just written it, instead of
// streaming every layer's full input from memory. With keep_all (training) every layer's output
// is a full tensor, as backward needs them; otherwise (inference) the intermediate runs live in
// per-thread buffers and only the last layer's output is a tensor. Same kernel and summation
// order as Conv2d::forward, so the result is bit-identical to the layer-by-layer path.
std::vector<Tensor> fused_pointwise(Sequential& net, size_t first, size_t last, const Tensor& x, bool keep_all) {
  constexpr size_t kRun = 1024;
  // Buffer planes one cache line longer than a run: 4 KB apart, every channel's line of a tile
  // would fall in the same L1 set, and the 6 channel blocks would re-read them from L2.
  constexpr size_t kPitch = kRun + 16;
  std::vector<const Conv2d*> convs;
  std::vector<std::vector<float>> packed;
  int widest = 0;
  for (size_t i = first; i <= last; ++i) {
    const auto& conv = static_cast<const Conv2d&>(net.layer(i));
    if (conv.config().kernel != 1 || conv.config().stride != 1)
      throw std::logic_error("fused_pointwise: layer " + conv.describe() + " is not 1x1");
    if (i == first && x.c() != conv.config().in_channels)
      throw std::invalid_argument("conv2d " + conv.describe() + ": input " + x.shape_string() +
                                  " has wrong channel count");
    convs.push_back(&conv);
    packed.push_back(kernel::pack_weights(conv.weight().value.data(), conv.config().out_channels,
                                          conv.config().in_channels, 1));
    widest = std::max(widest, conv.config().out_channels);
  }
  const size_t plane = x.plane_size();
  std::vector<Tensor> outputs;
  for (size_t l = 0; l < convs.size(); ++l)
    if (keep_all || l + 1 == convs.size())
      outputs.push_back(Tensor::uninitialized(x.n(), convs[l]->config().out_channels, x.h(), x.w()));
  const size_t runs = (plane + kRun - 1) / kRun;
  const int tap = 0;
  parallel_for(size_t(x.n()) * runs, [&](size_t task) {
    const int n = int(task / runs);
    const size_t p0 = (task % runs) * kRun, len = std::min(kRun, plane - p0);
    thread_local std::vector<float> buffers[2];
    if (!keep_all)
      for (auto& b : buffers)
        if (b.size() < size_t(widest) * kPitch) b.resize(size_t(widest) * kPitch);
    const float* in = x.plane(n, 0) + p0;
    size_t in_plane = plane;
    for (size_t l = 0; l < convs.size(); ++l) {
      const Conv2dConfig& cc = convs[l]->config();
      const bool to_tensor = keep_all || l + 1 == convs.size();
      float* out = to_tensor ? outputs[keep_all ? l : 0].plane(n, 0) + p0 : buffers[l % 2].data();
      kernel::DirectConv dc;
      dc.input = in;
      dc.in_plane = in_plane;
      dc.in_channels = cc.in_channels;
      dc.taps = &tap;
      dc.tap_count = 1;
      dc.packed = packed[l].data();
      dc.out_channels = cc.out_channels;
      dc.output = out;
      dc.out_plane = to_tensor ? plane : kPitch;
      dc.width = int(len);
      dc.bias = convs[l]->bias() ? convs[l]->bias()->value.data() : nullptr;
      dc.leaky = cc.leaky_relu;
      dc.slope = cc.leaky_slope;
      kernel::direct_conv_rows(dc, 0, 1);
      in = out;
      in_plane = dc.out_plane;
    }
  });
  return outputs;
}

// The runs of consecutive 1x1 layers that fused_pointwise computes together: 1-4 and 10-13.
constexpr size_t kPointwiseRuns[2][2] = {{0, 3}, {9, 12}};

}  // namespace

Tensor DenoiseNet::join_late(const Tensor& h, const Tensor* late) const {
  if (!late) throw std::invalid_argument("DenoiseNet " + describe() + ": the late planes are missing");
  if (late->n() != h.n() || late->c() != config_.late_channels || late->h() != h.h() || late->w() != h.w())
    throw std::invalid_argument("DenoiseNet " + describe() + ": late planes " + late->shape_string() +
                                " do not fit layer 1's output " + h.shape_string());
  return concat_channels({&h, late});
}

Tensor DenoiseNet::forward(const Tensor& x, const Tensor* late) {
  // As net_.forward(x, true), with the 1x1 runs fused (bit-identical). With late planes layer
  // 1 runs alone and activations[1] is its output joined to them, the input of layer 2.
  if (!config_.late_channels && late) throw std::invalid_argument("DenoiseNet " + describe() + " takes no late planes");
  std::vector<Tensor> activations{x};
  activations.reserve(net_.size() + 1);
  size_t next = 0;
  if (config_.late_channels) {
    reduced_ = std::move(fused_pointwise(net_, 0, 0, x, true).back());
    activations.push_back(join_late(reduced_, late));
    next = 1;
  }
  for (const auto& run : kPointwiseRuns) {
    const size_t first = std::max(run[0], next);
    for (; next < first; ++next) activations.push_back(net_.layer(next).forward(activations.back(), true));
    for (Tensor& t : fused_pointwise(net_, first, run[1], activations.back(), true))
      activations.push_back(std::move(t));
    next = run[1] + 1;
  }
  for (; next < net_.size(); ++next) activations.push_back(net_.layer(next).forward(activations.back(), true));
  Tensor y = activations.back();
  net_.set_training_activations(std::move(activations));
  return y;
}

Tensor DenoiseNet::infer(const Tensor& x, const Tensor* late) { return infer_back(infer_front(x, late)); }

Tensor DenoiseNet::infer_front(const Tensor& x, const Tensor* late) {
  if (!config_.late_channels && late) throw std::invalid_argument("DenoiseNet " + describe() + " takes no late planes");
  if (!config_.late_channels) return std::move(fused_pointwise(net_, 0, 3, x, false).back());  // layers 1-4
  return std::move(fused_pointwise(net_, 1, 3, join_late(fused_pointwise(net_, 0, 0, x, false).back(), late), false).back());
}

Tensor DenoiseNet::infer_back(const Tensor& front) {
  Tensor h = net_.layer(4).forward(front, false);
  for (size_t i = 5; i < 9; ++i) h = net_.layer(i).forward(h, false);
  return std::move(fused_pointwise(net_, 9, 12, h, false).back());  // layers 10-13
}

DenoiseNet::Activations DenoiseNet::take_activations() {
  Activations a{std::move(net_.training_activations()), std::move(reduced_)};
  net_.clear_cache();
  reduced_ = Tensor();
  return a;
}

void DenoiseNet::restore_activations(Activations activations) {
  net_.set_training_activations(std::move(activations.layers));
  reduced_ = std::move(activations.reduced);
}

Tensor DenoiseNet::backward(const Tensor& grad_out, bool want_input_grad) {
  // As net_.backward(), with each 1x1 run in one pass per pixel run (bit-identical); every
  // activation is dropped as soon as the layers that need it are done.
  std::vector<Tensor>& act = net_.training_activations();
  if (act.size() != net_.size() + 1) throw std::logic_error("DenoiseNet::backward without a preceding forward");
  check_same_shape(act.back(), grad_out, "DenoiseNet::backward: output gradient");
  const size_t bottom = config_.late_channels ? 1 : 0;  // layer 1 alone below the runs
  Tensor grad = grad_out;
  size_t top = net_.size();  // layers [0, top) are still to do
  for (size_t r = std::size(kPointwiseRuns); r-- > 0;) {
    const size_t first = std::max(kPointwiseRuns[r][0], bottom), last = kPointwiseRuns[r][1];
    for (; top > last + 1; act.pop_back()) {
      --top;
      grad = net_.layer(top).backward(act[top], act[top + 1], grad, true);
    }
    std::vector<Conv2d*> run;
    std::vector<const Tensor*> run_act{&act[first]};
    for (size_t i = first; i <= last; ++i) {
      run.push_back(static_cast<Conv2d*>(&net_.layer(i)));
      run_act.push_back(&act[i + 1]);
    }
    grad = pointwise_chain_backward(run, run_act, grad, first > 0 || want_input_grad);
    act.resize(first + 1);
    top = first;
  }
  if (bottom) {  // layer 1's share of layer 2's input gradient; the late planes' is dropped
    grad = split_channels(grad, {config_.first_width, config_.late_channels})[0];
    grad = pointwise_chain_backward({static_cast<Conv2d*>(&net_.layer(0))}, {&act[0], &reduced_}, grad,
                                    want_input_grad);
    reduced_ = Tensor();
    top = 0;
  }
  for (; top > 0; act.pop_back()) {
    --top;
    grad = net_.layer(top).backward(act[top], act[top + 1], grad, top > 0 || want_input_grad);
  }
  net_.clear_cache();
  return want_input_grad ? std::move(grad) : Tensor();
}

std::string DenoiseNet::describe() const {
  const auto& c = config_;
  return "DenoiseNet(N=" + std::to_string(c.input_channels) + ",K=" + std::to_string(c.first_width) +
         ",width=" + std::to_string(c.width) + ",out=" + std::to_string(c.output_channels) +
         ",padding=" + padding_name(c.padding) +
         (c.late_channels ? ",late=" + std::to_string(c.late_channels) : std::string()) + ")";
}

int DenoiseNet::output_size(int input_size) const {
  return config_.padding == Padding::Valid ? input_size - 2 * kReceptiveRadius : input_size;
}

double DenoiseNet::forward_macs(int b, int h, int w) const {
  double total = 0;
  int n = b, c = config_.input_channels;
  for (size_t i = 0; i < net_.size(); ++i) {
    const auto& conv = static_cast<const Conv2d&>(net_.layer(i));
    total += conv.forward_macs(n, h, w);
    conv.output_shape(n, c, h, w);
  }
  return total;
}

size_t DenoiseNet::parameter_count_for(const DenoiseNetConfig& c) {
  const size_t n = c.input_channels, k = c.first_width, w = c.width, o = c.output_channels;
  const size_t late = c.late_channels;
  return n * k                       // feature reduction, no bias
         + ((k + late) * w + w)      // layer 2
         + 2 * (w * w + w)           // layers 3-4
         + 5 * (9 * w * w + w)       // dilated 3x3
         + 3 * (w * w + w)           // layers 10-12
         + (w * o + o);              // output
}

DenoiseNetConfig parse_denoise_net_description(const std::string& text) {
  DenoiseNetConfig c;
  char padding[16] = {};
  const int fields = std::sscanf(text.c_str(), "DenoiseNet(N=%d,K=%d,width=%d,out=%d,padding=%15[a-z],late=%d)",
                                 &c.input_channels, &c.first_width, &c.width, &c.output_channels, padding,
                                 &c.late_channels);
  if (fields != 5 && fields != 6) throw std::runtime_error("not a DenoiseNet architecture description: '" + text + "'");
  try {
    c.padding = parse_padding(padding);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(std::string("DenoiseNet description: ") + e.what());
  }
  // The text comes from a file: bound the sizes before building anything from them (a damaged
  // or hostile checkpoint must not allocate gigabytes), and report bad sizes as bad files.
  constexpr int kMaxChannels = 1 << 16, kMaxWidth = 4096;
  if (c.input_channels < 1 || c.input_channels > kMaxChannels || c.first_width < 1 || c.first_width > kMaxWidth ||
      c.width < 1 || c.width > kMaxWidth || c.output_channels < 1 || c.output_channels > kMaxWidth ||
      c.late_channels < 0 || c.late_channels > kMaxWidth)
    throw std::runtime_error("DenoiseNet description with sizes out of range: '" + text + "'");
  try {
    DenoiseNet check(c);  // validates the sizes
    if (check.describe() != text) throw std::runtime_error("not a DenoiseNet architecture description: '" + text + "'");
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(std::string("DenoiseNet description: ") + e.what());
  }
  return c;
}

int width_for_baseline(int n_full, int m) {
  if (n_full <= 0 || m <= 0) throw std::invalid_argument("width_for_baseline: channel counts must be positive");
  return int(std::lround(48.0 * (n_full + 49) / (m + 49)));
}

}  // namespace st
