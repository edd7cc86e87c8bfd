// Temporal models (paper Appendix F; docs/REPRODUCTION.md §26): a generator that sees, besides
// the current frame's input, the two previous frames' whitened 1-spp colour and their output
// (the generated image, or the reference for the two frames a sequence starts from). Those
// twelve planes join the network after its feature reduction (DenoiseNet's late planes), as
// neither is part of the current frame's trace. What training and inference share is here.
#pragma once

#include <vector>

#include "apps/lib/learn/dataset.h"
#include "nn/tensor.h"

namespace st {

inline constexpr int kTemporalHistory = 2;                          // previous frames the generator sees
inline constexpr int kTemporalLateChannels = 6 * kTemporalHistory;  // colour and output of each
inline constexpr float kFrameInterval = 1.0f / 30;                  // frames at t0 + i/30
inline constexpr int kTemporalChunk = 3;                            // frames per temporal discriminator input

// A frame as the next ones see it.
struct SeenFrame {
  Tensor colour;  // (1, 3, H + 2 margin, W + 2 margin): the whitened 1-spp colour of its input
  Tensor output;  // (1, 3, H, W) in [0, 1]: the generated image, or the reference
};

// The generator's late planes for the frame after `newer`: colour and output of `older`, then
// of `newer`. An output covers the tile only, the planes the whole input window: it is
// extended over the margin by repeating its border pixels (our choice; the paper does not
// say). Throws std::invalid_argument on mismatched sizes.
Tensor late_planes(const SeenFrame& older, const SeenFrame& newer, int margin);

// Each tile made a sequence of `frames` tiles: the same camera and window at t0 + f/30.
// Frame f of sequence s is tile s·frames + f of the result.
TileSet sequence_tiles(const TileSet& tiles, int frames);

// Planes `channels` of image b of `x`, as a (1, channels.size(), H, W) tensor.
Tensor channels_of(const Tensor& x, const std::vector<int>& channels, int b = 0);

// A network output as the next frame sees it: NaN -> 0, clipped to [0, 1].
Tensor clipped_output(const Tensor& output);

}  // namespace st
