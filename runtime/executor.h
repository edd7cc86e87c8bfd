// The trace-emitting executor: runs a compiled Program for many samples at once.
//
// Contract (fixed; the renderer and apps build on it):
// - Samples are a flat index range [0, count). The caller lays them out (the renderer
//   uses row-major pixels of a window, so every plane below is an image plane).
// - inputs[s] points at the values of Program::inputs[s]: `count` 32-bit values (float,
//   or int/uint/bool bit patterns per InputSlot::type), or exactly one value when the slot
//   is a Uniform (broadcast). A slot the program never reads may be null.
// - output_planes has one entry per output component, outputs in Program::outputs order,
//   components in order (fragColor.r, .g, .b, .a, then normal.x, ...); each is `count`
//   floats or null (not wanted).
// - trace_planes has one entry per Program::trace channel (or is empty: no trace); each
//   is `count` floats or null. Bool values are written as 0/1, i32/u32 converted to float.
// - trace_transforms is empty or has one entry per trace plane: that plane then receives
//   each value x mapped as PlaneTransform says (what runtime/whitening.h applies, so a
//   trace can be whitened as it is stored instead of in a second pass over memory).
// - Results are bit-identical for any thread count and chunk size.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <vector>

#include "compiler/ir.h"
#include "runtime/texture_sampler.h"

namespace st {

struct ExecutorOptions {
  int threads = 0;          // 0: all cores (TBB default arena)
  // Samples per work item (SoA lane count). Each kernel call costs a dispatch whatever its
  // length, so longer chunks pay it over more lanes, until a chunk's live values leave L1
  // or, in loops with early exit, fewer chunks have every lane done (bench_render_vs_llvmpipe
  // --plain-only --versus-chunk times two sizes side by side).
  size_t chunk = 512;
  // Samples per work item in runs given trace planes; 0: kTraceChunkFactor * chunk. Each
  // traced value goes to its plane as one run of this many floats: short runs (1 KiB, 256
  // samples) keep the streaming stores well below the machine's write bandwidth, runs of
  // 8 KiB come close to it (bench_render_vs_llvmpipe --chunk prints the times).
  size_t trace_chunk = 0;
};
inline constexpr size_t kTraceChunkFactor = 4;

// The 32-bit pattern an input slot of type `t` holds for the value v (float bits, or the
// integer or bool converted): what a caller puts behind Executor::run's input pointers.
uint32_t input_bits(double v, Type t);

// z = x·scale + bias clamped to [−limit, limit], nan_value where x is NaN (±Inf saturate).
// The identity is {1, 0, +Inf, NaN}.
struct PlaneTransform {
  float scale = 1, bias = 0;
  float limit = std::numeric_limits<float>::infinity();
  float nan_value = std::numeric_limits<float>::quiet_NaN();
};

class Executor {
 public:
  Executor(const Program& program, ExecutorOptions options = {});
  ~Executor();
  Executor(const Executor&) = delete;
  Executor& operator=(const Executor&) = delete;

  void run(size_t count, std::span<const void* const> inputs, std::span<float* const> output_planes,
           std::span<float* const> trace_planes, const TextureSampler* textures = nullptr,
           std::span<const PlaneTransform> trace_transforms = {}) const;

  // Number of output component planes (sum of Program::outputs[i].components.size()).
  size_t output_plane_count() const;

  // Share of the instructions of a run without trace planes that are guarded and may be
  // skipped (in a chunk whose guard is false on every lane), 0..1. Where it is large
  // (unrolled loops with early exit), laying out samples so that a chunk is a compact
  // image patch pays.
  double skippable_share() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace st
