// Trace whitening (paper §3.3, Appendix B): per channel, a clamping range measured once on
// training data is mapped to [−1, 1]; applying it clamps to [−2, 2] so that a network can
// extrapolate a little but never sees 1e30, ±Inf or NaN.
//
// Per channel, over its finite values (NaN and ±Inf are ignored for the statistics):
//   - at most `discrete_limit` distinct finite values: no clamping, range [min, max];
//   - otherwise P0, P1 = the p-th and (100−p)-th percentiles (nearest rank on the sorted
//     sample, index ⌊q(n−1)⌋), range [P0 − γ(P1 − P0), P1 + γ(P1 − P0)];
//     when P0 = P1 the channel is treated as constant at P0 (but see the variants below).
//   - scale and bias map the range to [−1, 1]; a constant channel (empty range) gets
//     scale 1 and maps its value to 0 (−1 in the reference variant).
// Applying: z = clamp(scale·x + bias, −2, 2); ±Inf saturate at ±2; NaN becomes −1 (the low
// end of the clamping range, the paper) or 0 with `nan_to_zero` (docs/REPRODUCTION.md §15).
// Two variants:
//   - the paper's (default): as above;
//   - the released implementation's (`clip_to_observed`, what `train` uses): the range never extends past the observed [min, max]; a non-discrete
//     channel whose two percentiles are equal uses [min, max] instead of being squashed to
//     a constant; a constant channel maps to −1 instead of 0 (behind a bias-free first
//     layer it then acts as that layer's bias).
//
// Callers whiten every network input channel the same way: the trace planes followed by
// the two sub-pixel jitter planes (docs/REPRODUCTION.md §6) are simply N + 2 channels.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "runtime/executor.h"

namespace st {

struct WhiteningOptions {
  double percentile = 5;          // p
  double gamma = 2;               // γ
  int discrete_limit = 10;        // channels with at most this many distinct finite values are not clamped
  float output_clamp = 2;         // apply time: results clamped to [−c, c]
  bool clip_to_observed = false;  // reference variant: range within the observed [min, max]
  bool nan_to_zero = false;       // reference variant: NaN → 0 instead of the low end (−1)
  bool released_edge_cases = true;  // with clip_to_observed: the edge cases below (not saved)
  size_t reservoir_size = 16384;  // values kept per channel; statistics are exact below this
  uint64_t seed = 0x5eed;         // reservoir sampling
};

// The released implementation's variant, which every model of ours trains with: the range
// within the observed [min, max], NaN to 0.
inline WhiteningOptions released_whitening_options() {
  WhiteningOptions o;
  o.clip_to_observed = true;
  o.nan_to_zero = true;
  return o;
}

struct ChannelWhitening {
  float lo = 0, hi = 0;        // clamping range (mapped to [−1, 1])
  float scale = 1, bias = 0;   // z = scale·x + bias
  float nan_value = -1;        // z for NaN
  bool discrete = false;       // at most discrete_limit distinct finite values
};

struct WhiteningStats {
  static constexpr int kVersion = 1;

  std::vector<ChannelWhitening> channels;
  WhiteningOptions options;    // what produced them (saved; reservoir/seed informational)
  std::string tag;             // what they belong to (e.g. shader name + trace manifest hash), one line

  size_t size() const { return channels.size(); }
  // The scalar definition of the mapping; whiten_planes agrees with it bit for bit.
  float apply(size_t channel, float x) const;

  // Atomic write (temporary file + rename). Throws std::runtime_error naming the file.
  void save(const std::string& path) const;
  // Throws std::runtime_error naming the file when it is missing, corrupt (checksum,
  // syntax) or of another version.
  static WhiteningStats load(const std::string& path);
  // Throws std::runtime_error naming `path` when these statistics were made for a different
  // channel count or tag (an empty expected tag is not checked).
  void require_compatible(size_t channels, std::string_view expected_tag, const std::string& path) const;
};

// Streams many tiles with bounded memory: per channel a reservoir of `reservoir_size`
// values (the same sample positions for every channel), plus exact min/max and distinct
// finite values. Exact when at most reservoir_size values per channel are added.
class WhiteningAccumulator {
 public:
  WhiteningAccumulator(size_t channels, const WhiteningOptions& options = {});
  ~WhiteningAccumulator();
  WhiteningAccumulator(WhiteningAccumulator&&) noexcept;
  WhiteningAccumulator& operator=(WhiteningAccumulator&&) noexcept;

  // planes[c] points at `count` values of channel c (one tile). Multithreaded over channels.
  void add(const std::vector<const float*>& planes, size_t count);
  size_t values_per_channel() const;

  // Sharded accumulation (several processes, each rendering some of the tiles): every shard
  // calls add for its own tiles and skip for the others', all in the same order, so that
  // every shard makes the same sampling decisions. One shard then merges the others'
  // serialized states; it finishes with exactly the statistics of one accumulator that
  // added every tile. merge throws std::invalid_argument for a state of other options, of
  // another tile sequence, or overlapping this one.
  void skip(size_t count);
  std::string serialize() const;
  void merge(std::string_view shard);

  // Throws std::logic_error when some skipped values were never merged.
  WhiteningStats finish() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Channel `channel`'s mapping as a PlaneTransform (runtime/executor.h), so that a trace
// plane can be whitened by the executor as it is stored; bit for bit what apply() gives.
PlaneTransform whitening_transform(const WhiteningStats& stats, size_t channel);

WhiteningStats compute_whitening(const std::vector<const float*>& channel_planes, size_t count_per_plane,
                                 const WhiteningOptions& options = {});

// Whitens planes[c] (count values each) in place with channel c's parameters; vectorised
// and multithreaded (TBB). Throws std::invalid_argument when the plane count differs.
void whiten_planes(const WhiteningStats& stats, std::span<float* const> planes, size_t count);

// The same mapping from source planes into destination planes (count values each) in one
// pass: what a network input is built with, reading each trace value once.
void whiten_planes_into(const WhiteningStats& stats, std::span<const float* const> sources,
                        std::span<float* const> destinations, size_t count);

}  // namespace st
