#include "apps/lib/learn/temporal.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace st {

Tensor late_planes(const SeenFrame& older, const SeenFrame& newer, int margin) {
  const Tensor& c = newer.colour;
  const int H = c.h(), W = c.w();
  for (const SeenFrame* f : {&older, &newer})
    if (f->colour.n() != 1 || f->colour.c() != 3 || f->colour.h() != H || f->colour.w() != W ||
        f->output.n() != 1 || f->output.c() != 3 || f->output.h() != H - 2 * margin ||
        f->output.w() != W - 2 * margin)
      throw std::invalid_argument("late_planes: colour " + f->colour.shape_string() + " and output " +
                                  f->output.shape_string() + " do not fit a " + std::to_string(margin) +
                                  "-pixel margin");
  Tensor late = Tensor::uninitialized(1, kTemporalLateChannels, H, W);
  int k = 0;
  for (const SeenFrame* f : {&older, &newer}) {
    for (int ch = 0; ch < 3; ++ch, ++k) std::copy_n(f->colour.plane(0, ch), c.plane_size(), late.plane(0, k));
    const int h = f->output.h(), w = f->output.w();
    for (int ch = 0; ch < 3; ++ch, ++k)
      for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
          late.at(0, k, y, x) = f->output.at(0, ch, std::clamp(y - margin, 0, h - 1), std::clamp(x - margin, 0, w - 1));
  }
  return late;
}

TileSet sequence_tiles(const TileSet& tiles, int frames) {
  if (frames < 1) throw std::invalid_argument("a sequence has at least one frame");
  auto expand = [frames](const std::vector<TileSpec>& in) {
    std::vector<TileSpec> out;
    out.reserve(in.size() * size_t(frames));
    for (const TileSpec& t : in)
      for (int f = 0; f < frames; ++f) {
        out.push_back(t);
        out.back().view.time = t.view.time + float(f) * kFrameInterval;
      }
    return out;
  };
  return {expand(tiles.train), expand(tiles.validation)};
}

Tensor channels_of(const Tensor& x, const std::vector<int>& channels, int b) {
  Tensor out = Tensor::uninitialized(1, int(channels.size()), x.h(), x.w());
  for (size_t k = 0; k < channels.size(); ++k)
    std::copy_n(x.plane(b, channels[k]), x.plane_size(), out.plane(0, int(k)));
  return out;
}

Tensor clipped_output(const Tensor& output) {
  Tensor out = output;
  for (size_t i = 0; i < out.size(); ++i) {
    float& v = out.data()[i];
    v = std::isnan(v) ? 0.0f : std::clamp(v, 0.0f, 1.0f);
  }
  return out;
}

}  // namespace st
