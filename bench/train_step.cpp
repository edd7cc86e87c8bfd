// A full training step of `train` (render the 1-spp input with its trace, whiten, network
// forward + backward + Adam) against the network step alone at the same shape, over a real
// dataset of one shader, and the one-off whitening of a full 960x640 test frame in `infer`
// against its network pass, as two passes and fused into the executor's trace stores.
// Targets (issue 14): full step <= 1.3x the network step; whitening of a frame <= 5% of its
// network time.
//
//   bench_train_step [shader.glsl] [features trace|rgbx] [steps]   (defaults: mandelbrot trace 8)
//
// The tiles are drawn uniformly from training views (no selection, no references: the
// target is the 1-spp colour, which times the same). Medians over the steps; threads = all.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "apps/lib/learn/dataset.h"
#include "apps/lib/learn/denoise_config.h"
#include "apps/lib/learn/denoise_model.h"
#include "apps/lib/learn/evaluation.h"
#include "nn/adam.h"
#include "nn/loss.h"
#include "runtime/whitening.h"

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const std::string shader = argc > 1 ? argv[1] : "shaders/mandelbrot.glsl";
  const std::string features = argc > 2 ? argv[2] : "trace";
  const int steps = argc > 3 ? std::max(2, std::atoi(argv[3])) : 8;
  try {
    st::DenoiseConfig config = st::preset_config("cpu");
    config.shader = shader;
    config.features = st::parse_feature_set(features);
    const st::DenoiseScene scene = st::load_denoise_scene(shader, config.trace_choice());
    const st::ModelShape shape = st::model_shape(scene, config);
    const int T = config.tile_size, window = T + 2 * config.margin, batch = config.batch;

    st::TileSet tiles;
    const auto views = scene.views("train", steps * batch, config.data_seed);
    for (int i = 0; i < steps * batch; ++i)
      tiles.train.push_back({views[size_t(i)], (i * 97) % (scene.settings.image_width - T), (i * 61) % (scene.settings.image_height - T)});
    st::DenoiseDataset data(scene, config, tiles, "", 0);
    const bool with_trace = config.features == st::FeatureSet::Trace;

    // Whitening statistics from the first batch's tiles (untimed; train measures them once).
    st::Frame frame;
    st::WhiteningAccumulator acc(size_t(shape.layout.size()), st::denoise_whitening_options(config));
    for (int b = 0; b < batch; ++b) {
      data.render_input(false, size_t(b), 1 + b, with_trace, frame);
      acc.add(st::feature_planes(frame, shape.layout), size_t(window) * window);
    }
    st::WhiteningStats stats = acc.finish();
    st::fix_colour_channels(stats, shape.layout);

    st::DenoiseNet net(shape.net);
    st::Adam adam(net.parameters());
    st::Tensor input(batch, shape.layout.size(), window, window), target(batch, 3, T, T);
    std::vector<double> render, whiten, network, network_alone;
    for (int step = 0; step < steps; ++step) {
      double r = 0, w = 0;
      for (int b = 0; b < batch; ++b) {
        auto t = Clock::now();
        data.render_input(false, size_t(step * batch + b), 100 + step * batch + b, with_trace, frame);
        r += seconds_since(t);
        t = Clock::now();
        st::fill_whitened(frame, shape.layout, stats, input, b);
        w += seconds_since(t);
      }
      auto t = Clock::now();
      const st::Tensor prediction = net.forward(input);
      const st::LossResult loss = st::basic_loss(prediction, target, nullptr);
      net.backward(loss.grad);
      adam.step();
      adam.zero_grad();
      network.push_back(seconds_since(t));
      render.push_back(r);
      whiten.push_back(w);
    }
    // The network step alone, on the same input (no render, no whitening in between).
    for (int step = 0; step < steps; ++step) {
      const auto t = Clock::now();
      const st::Tensor prediction = net.forward(input);
      const st::LossResult loss = st::basic_loss(prediction, target, nullptr);
      net.backward(loss.grad);
      adam.step();
      adam.zero_grad();
      network_alone.push_back(seconds_since(t));
    }
    std::vector<double> full(static_cast<size_t>(steps));
    for (int i = 0; i < steps; ++i) full[size_t(i)] = render[size_t(i)] + whiten[size_t(i)] + network[size_t(i)];
    std::printf("%s, %s: N = %d, K = %d, batch %d x %d^2 (+%d margin), %d steps, medians\n", shader.c_str(),
                features.c_str(), shape.layout.size(), shape.net.first_width, batch, T, config.margin, steps);
    std::printf("  training step: render %.1f ms, whiten %.1f ms, network %.1f ms, full %.1f ms\n",
                1e3 * median(render), 1e3 * median(whiten), 1e3 * median(network), 1e3 * median(full));
    std::printf("  network step alone %.1f ms; full / network alone = %.3f (target <= 1.3)\n",
                1e3 * median(network_alone), median(full) / median(network_alone));

    // infer: one full test frame (the image with its margin): render and whitening, first
    // as two passes (a trace frame, then whitened into the input), then with the trace
    // whitened as the executor stores it straight into the input (what infer does),
    // interleaved; against the network pass.
    st::RenderRequest r = scene.request(scene.views("test_similar", 1, 1)[0], 0);
    r.x0 -= config.margin, r.y0 -= config.margin, r.width += 2 * config.margin, r.height += 2 * config.margin;
    r.trace = r.jitter_channels = with_trace;
    std::vector<double> two_pass, fused, big_whiten, big_network;
    for (int rep = 0; rep < 5; ++rep) {
      auto t = Clock::now();
      {
        const st::Frame big = scene.renderer->render(r);
        const auto w = Clock::now();
        st::Tensor x = st::Tensor::uninitialized(1, shape.layout.size(), r.height, r.width);
        st::fill_whitened(big, shape.layout, stats, x, 0);
        big_whiten.push_back(seconds_since(w));
      }
      two_pass.push_back(seconds_since(t));
      t = Clock::now();
      st::Tensor x = st::Tensor::uninitialized(1, shape.layout.size(), r.height, r.width);
      st::RenderRequest q = r;
      if (q.trace) st::whiten_trace_as_stored(q, scene.program.trace.size(), shape.layout, stats, x, 0);
      const st::Frame rest = scene.renderer->render(q);
      st::fill_whitened(rest, shape.layout, stats, x, 0, true);
      fused.push_back(seconds_since(t));
      if (rep < 2) {
        t = Clock::now();
        net.infer(x);
        big_network.push_back(seconds_since(t));
      }
    }
    std::printf("  infer, %dx%d frame: render + whiten %.1f ms as two passes (of which whiten %.1f ms), %.1f ms with the "
                "trace whitened as it is stored (%.2fx); network %.1f ms\n",
                r.width, r.height, 1e3 * median(two_pass), 1e3 * median(big_whiten), 1e3 * median(fused),
                median(fused) / median(two_pass), 1e3 * median(big_network));
    std::printf("  whitening beyond the render, fused: %.1f%% of the network (target <= 5%%); two passes: %.1f%%\n",
                100 * std::max(0.0, median(fused) - median(two_pass) + median(big_whiten)) / median(big_network),
                100 * median(big_whiten) / median(big_network));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_train_step: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
