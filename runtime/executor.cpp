// The executor: runs an exec::Plan (runtime/exec_plan.h) over chunks of samples.
//
// Per run, scalar values (constants, uniforms and ops over them) are computed once with
// eval_op. Chunks of ExecutorOptions::chunk samples (trace_chunk with trace planes) are
// handed to TBB workers inside a task_arena of `threads` threads (the caller's, when it
// has that size); each worker owns a workspace of lane buffers (one per plan slot), kept
// from run to run with the plan's operands bound to its addresses.
// Within a chunk the instructions run in program order, each one kernel
// call over all lanes; after a guard instruction we record whether any lane is true, and
// an instruction whose guard is false everywhere (and whose value nobody can observe,
// see build_plan) is skipped, together with the whole stretch of instructions under the
// same or nested guards. Results are per lane, so they do not depend on the chunking or
// on which thread ran a chunk.
#include "runtime/executor.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <bit>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <limits>
#include <new>
#include <stdexcept>
#include <string>
#include <string_view>

#if defined(__AVX512F__) || defined(__AVX2__)
#include <immintrin.h>
#endif

#include "compiler/scalar_ops.h"
#include "runtime/exec_plan.h"

namespace st {
namespace {

// Lane buffers are 64-byte aligned and a multiple of 16 lanes apart.
struct AlignedLanes {
  uint32_t* data = nullptr;
  explicit AlignedLanes(size_t count)
      : data(static_cast<uint32_t*>(::operator new[](std::max<size_t>(count, 1) * sizeof(uint32_t),
                                                    std::align_val_t(64)))) {}
  ~AlignedLanes() { ::operator delete[](data, std::align_val_t(64)); }
  AlignedLanes(const AlignedLanes&) = delete;
  AlignedLanes& operator=(const AlignedLanes&) = delete;
};

// One instruction with its operands resolved to addresses in a workspace: the dispatch
// loop then only calls (no per-operand switch). Operands that are per-lane inputs are
// re-pointed per chunk (BoundPlan::input_args).
struct BoundInstruction {
  exec::KernelArgs k;
  exec::Kernel kernel = nullptr;
  int32_t sets_flag = -1;
  int32_t zero_flag = -1;
  bool zero_unread = false;
  uint32_t first_write = 0, num_writes = 0;
};

struct InputArg {
  uint32_t instruction;
  uint8_t arg;
  uint32_t input;  // input slot
};

struct BoundPlan {
  const exec::Plan* plan = nullptr;
  std::vector<BoundInstruction> instructions;
  std::vector<InputArg> input_args;
  size_t n = 0;                                // lane count the KernelArgs hold
  const TextureSampler* textures = nullptr;    // sampler the KernelArgs hold
};

// A worker thread's lane buffers, kept for the Executor's lifetime (sized for the larger
// of its two plans): runs after the first fault in no pages and rebind nothing.
struct Workspace {
  AlignedLanes slots;
  AlignedLanes scratch;
  std::vector<uint8_t> flags;
  std::vector<uint32_t> scalars;  // this run's scalar table (a copy: stable addresses)
  uint64_t run_id = 0;            // run whose scalars are in `scalars`
  BoundPlan bound[2];             // [0] traced, [1] untraced
  Workspace(size_t slot_lanes, size_t stride, size_t num_flags, size_t num_scalars)
      : slots(slot_lanes), scratch(3 * stride), flags(num_flags, 0), scalars(num_scalars, 0) {}
};

void bind(BoundPlan& b, const exec::Plan& plan, Workspace& ws, size_t stride) {
  b.plan = &plan;
  b.instructions.assign(plan.instructions.size(), {});
  b.input_args.clear();
  for (size_t j = 0; j < plan.instructions.size(); ++j) {
    const exec::Instruction& in = plan.instructions[j];
    BoundInstruction& bi = b.instructions[j];
    bi.kernel = in.kernel;
    bi.sets_flag = in.sets_flag;
    bi.zero_flag = in.zero_flag;
    bi.zero_unread = in.zero_unread;
    bi.first_write = in.first_write;
    bi.num_writes = in.num_writes;
    bi.k.imm = in.imm;
    bi.k.dst = ws.slots.data + size_t(in.dst) * stride;
    bi.k.scratch = reinterpret_cast<float*>(ws.scratch.data);
    for (int a = 0; a < in.num_args; ++a) {
      const exec::Location l = in.args[a];
      switch (l.kind) {
        case exec::Location::Slot: bi.k.arg[a] = ws.slots.data + size_t(l.index) * stride; break;
        case exec::Location::Scalar:
          bi.k.arg[a] = ws.scalars.data() + l.index;
          bi.k.scalar[a] = true;
          break;
        case exec::Location::Input:
          b.input_args.push_back({static_cast<uint32_t>(j), static_cast<uint8_t>(a), l.index});
          break;
      }
    }
  }
  b.n = 0;
  b.textures = nullptr;
}

// Planes are float: bools become 0/1, integers are converted to the nearest float, and
// every NaN is written as the one quiet NaN. (Which NaN an IEEE op returns when several
// meet depends on operand order, which the compiler may swap for commutative ops; so NaN
// payloads are unspecified inside, and canonical in every plane, keeping planes
// bit-identical across chunk sizes and builds.)
float plane_value(Type type, uint32_t bits) {
  switch (type) {
    case Type::F32: {
      float f;
      std::memcpy(&f, &bits, sizeof f);
      return f != f ? std::numeric_limits<float>::quiet_NaN() : f;
    }
    case Type::I32: return static_cast<float>(static_cast<int32_t>(bits));
    case Type::U32: return static_cast<float>(bits);
    case Type::Bool: return bits != 0 ? 1.0f : 0.0f;
  }
  return 0.0f;
}

// PlaneTransform's mapping; `t` null: none. The vector versions below are the same selects.
inline float transformed(float x, const PlaneTransform* t) {
  if (!t) return x;
  float z = x * t->scale + t->bias;
  z = z < -t->limit ? -t->limit : z;
  z = z > t->limit ? t->limit : z;
  return x != x ? t->nan_value : z;
}

#if defined(__AVX512F__)
template <Type T>
inline __m512 plane_values16(const uint32_t* src) {
  const __m512i x = _mm512_loadu_si512(src);
  if constexpr (T == Type::F32) {
    const __m512 v = _mm512_castsi512_ps(x);
    return _mm512_mask_mov_ps(v, _mm512_cmp_ps_mask(v, v, _CMP_UNORD_Q),
                              _mm512_set1_ps(std::numeric_limits<float>::quiet_NaN()));
  } else if constexpr (T == Type::I32) {
    return _mm512_maskz_cvtepi32_ps(0xffff, x);  // maskz: no "undefined" operand (GCC 12 warns)
  } else if constexpr (T == Type::U32) {
    return _mm512_maskz_cvtepu32_ps(0xffff, x);
  } else {
    return _mm512_maskz_mov_ps(_mm512_test_epi32_mask(x, x), _mm512_set1_ps(1.0f));
  }
}

// Planes are far larger than the caches and not read back by the executor: streaming
// (non-temporal) stores skip the read-for-ownership of every line, so memory carries the
// written data only, without first reading each line (bench_render_vs_llvmpipe prints the
// streaming-store bandwidth). The caller fences once per chunk.
inline __m512 transformed16(__m512 x, const PlaneTransform& t) {
  __m512 z = _mm512_add_ps(_mm512_mul_ps(x, _mm512_set1_ps(t.scale)), _mm512_set1_ps(t.bias));
  z = _mm512_mask_mov_ps(z, _mm512_cmp_ps_mask(z, _mm512_set1_ps(-t.limit), _CMP_LT_OQ), _mm512_set1_ps(-t.limit));
  z = _mm512_mask_mov_ps(z, _mm512_cmp_ps_mask(z, _mm512_set1_ps(t.limit), _CMP_GT_OQ), _mm512_set1_ps(t.limit));
  return _mm512_mask_mov_ps(z, _mm512_cmp_ps_mask(x, x, _CMP_UNORD_Q), _mm512_set1_ps(t.nan_value));
}

template <Type T>
void stream_plane(const uint32_t* src, float* dst, size_t n, const PlaneTransform* t) {
  size_t i = 0;
  while (i < n && (reinterpret_cast<uintptr_t>(dst + i) & 63) != 0) {
    dst[i] = transformed(plane_value(T, src[i]), t);
    ++i;
  }
  if (t) {
    for (; i + 16 <= n; i += 16) _mm512_stream_ps(dst + i, transformed16(plane_values16<T>(src + i), *t));
  } else {
    for (; i + 16 <= n; i += 16) _mm512_stream_ps(dst + i, plane_values16<T>(src + i));
  }
  for (; i < n; ++i) dst[i] = transformed(plane_value(T, src[i]), t);
}
#elif defined(__AVX2__)
// The same with 8 lanes. AVX2 has no unsigned conversion: a u32 is hi·2^16 + lo, both parts
// exact in float, so their one rounded sum is float(u32) as the scalar cast rounds it.
template <Type T>
inline __m256 plane_values8(const uint32_t* src) {
  const __m256i x = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(src));
  if constexpr (T == Type::F32) {
    const __m256 v = _mm256_castsi256_ps(x);
    return _mm256_blendv_ps(v, _mm256_set1_ps(std::numeric_limits<float>::quiet_NaN()), _mm256_cmp_ps(v, v, _CMP_UNORD_Q));
  } else if constexpr (T == Type::I32) {
    return _mm256_cvtepi32_ps(x);
  } else if constexpr (T == Type::U32) {
    const __m256 hi = _mm256_cvtepi32_ps(_mm256_srli_epi32(x, 16));
    const __m256 lo = _mm256_cvtepi32_ps(_mm256_and_si256(x, _mm256_set1_epi32(0xffff)));
    return _mm256_add_ps(_mm256_mul_ps(hi, _mm256_set1_ps(65536.0f)), lo);
  } else {
    const __m256i zero = _mm256_cmpeq_epi32(x, _mm256_setzero_si256());
    return _mm256_andnot_ps(_mm256_castsi256_ps(zero), _mm256_set1_ps(1.0f));
  }
}

inline __m256 transformed8(__m256 x, const PlaneTransform& t) {
  __m256 z = _mm256_add_ps(_mm256_mul_ps(x, _mm256_set1_ps(t.scale)), _mm256_set1_ps(t.bias));
  z = _mm256_blendv_ps(z, _mm256_set1_ps(-t.limit), _mm256_cmp_ps(z, _mm256_set1_ps(-t.limit), _CMP_LT_OQ));
  z = _mm256_blendv_ps(z, _mm256_set1_ps(t.limit), _mm256_cmp_ps(z, _mm256_set1_ps(t.limit), _CMP_GT_OQ));
  return _mm256_blendv_ps(z, _mm256_set1_ps(t.nan_value), _mm256_cmp_ps(x, x, _CMP_UNORD_Q));
}

template <Type T>
void stream_plane(const uint32_t* src, float* dst, size_t n, const PlaneTransform* t) {
  size_t i = 0;
  while (i < n && (reinterpret_cast<uintptr_t>(dst + i) & 31) != 0) {
    dst[i] = transformed(plane_value(T, src[i]), t);
    ++i;
  }
  if (t) {
    for (; i + 8 <= n; i += 8) _mm256_stream_ps(dst + i, transformed8(plane_values8<T>(src + i), *t));
  } else {
    for (; i + 8 <= n; i += 8) _mm256_stream_ps(dst + i, plane_values8<T>(src + i));
  }
  for (; i < n; ++i) dst[i] = transformed(plane_value(T, src[i]), t);
}
#endif

void write_plane(Type type, const uint32_t* src, float* dst, size_t n, const PlaneTransform* t) {
#if defined(__AVX512F__) || defined(__AVX2__)
  switch (type) {
    case Type::F32: return stream_plane<Type::F32>(src, dst, n, t);
    case Type::I32: return stream_plane<Type::I32>(src, dst, n, t);
    case Type::U32: return stream_plane<Type::U32>(src, dst, n, t);
    case Type::Bool: return stream_plane<Type::Bool>(src, dst, n, t);
  }
#else
  for (size_t i = 0; i < n; ++i) dst[i] = transformed(plane_value(type, src[i]), t);
#endif
}

void end_of_plane_writes() {
#if defined(__AVX512F__) || defined(__AVX2__)
  _mm_sfence();  // make the streaming stores visible before the chunk counts as done
#endif
}

void fill_plane(Type type, uint32_t bits, float* dst, size_t n, const PlaneTransform* t) {
  std::fill(dst, dst + n, transformed(plane_value(type, bits), t));
}

// Message building without `"literal" + std::string` (GCC 12 warns falsely on it).
std::string concat(std::initializer_list<std::string_view> parts) {
  std::string s;
  for (std::string_view p : parts) s.append(p);
  return s;
}

// Whether a guard holds on some lane. Guards are mostly all true (early loop iterations)
// or all false (late ones): 64 lanes at a time with an early exit, in 512-bit ORs on two
// accumulators (GCC made it one serial 256-bit OR chain, which showed in the dispatch loop of
// loop-heavy programs).
bool any_true(const uint32_t* lanes, size_t n) {
  size_t i = 0;
#if defined(__AVX512F__)
  for (; i + 64 <= n; i += 64) {
    const __m512i a = _mm512_or_si512(_mm512_loadu_si512(lanes + i), _mm512_loadu_si512(lanes + i + 16));
    const __m512i b = _mm512_or_si512(_mm512_loadu_si512(lanes + i + 32), _mm512_loadu_si512(lanes + i + 48));
    if (_mm512_test_epi32_mask(_mm512_or_si512(a, b), _mm512_or_si512(a, b)) != 0) return true;
  }
#endif
  uint32_t any = 0;
  for (; i < n; ++i) any |= lanes[i];
  return any != 0;
}

}  // namespace

struct Executor::Impl {
  // Two linearisations: with the trace, and for runs without trace planes (only the
  // outputs' dependencies, and more that guards may skip).
  exec::Plan traced, untraced;
  std::vector<InputSlot> inputs;
  ExecutorOptions options;
  // Lanes per chunk and between slot buffers: [0] runs with trace planes, [1] without.
  size_t chunk[2] = {0, 0}, stride[2] = {0, 0};  // set from ExecutorOptions
  std::unique_ptr<tbb::task_arena> arena;
  std::unique_ptr<tbb::enumerable_thread_specific<Workspace>> workspaces;
  mutable std::atomic<uint64_t> runs{0};

  std::string input_name(uint32_t slot) const {
    if (slot >= inputs.size()) return concat({"#", std::to_string(slot)});
    return concat({inputs[slot].name, ".", std::to_string(inputs[slot].component)});
  }
};

Executor::Executor(const Program& program, ExecutorOptions options) : impl_(std::make_unique<Impl>()) {
  Impl& im = *impl_;
  im.traced = exec::build_plan(program, true);
  im.untraced = exec::build_plan(program, false);
  im.inputs = program.inputs;
  im.options = options;
  im.chunk[1] = std::max<size_t>(1, options.chunk);
  im.chunk[0] = options.trace_chunk > 0 ? options.trace_chunk : kTraceChunkFactor * im.chunk[1];
  for (int w = 0; w < 2; ++w) im.stride[w] = (im.chunk[w] + 15) / 16 * 16;
  // More threads than cores only makes TBB print a warning and ignore the surplus.
  if (options.threads > 0)
    im.arena = std::make_unique<tbb::task_arena>(std::min(options.threads, tbb::info::default_concurrency()));
  else im.arena = std::make_unique<tbb::task_arena>();
  im.workspaces = std::make_unique<tbb::enumerable_thread_specific<Workspace>>(
      std::max(im.traced.num_slots * im.stride[0], im.untraced.num_slots * im.stride[1]),
      std::max(im.stride[0], im.stride[1]),
      std::max(im.traced.num_flags, im.untraced.num_flags), std::max(im.traced.num_scalars, im.untraced.num_scalars));
}

Executor::~Executor() = default;

size_t Executor::output_plane_count() const { return impl_->traced.output_planes; }

double Executor::skippable_share() const {
  const exec::Plan& p = impl_->untraced;
  return p.instructions.empty() ? 0.0 : double(p.skippable) / double(p.instructions.size());
}

uint32_t input_bits(double v, Type t) {
  switch (t) {
    case Type::F32: return std::bit_cast<uint32_t>(float(v));
    case Type::I32: return uint32_t(int32_t(v));
    case Type::U32: return uint32_t(v);
    case Type::Bool: return v != 0 ? 1u : 0u;
  }
  return 0;
}

void Executor::run(size_t count, std::span<const void* const> inputs, std::span<float* const> output_planes,
                   std::span<float* const> trace_planes, const TextureSampler* textures,
                   std::span<const PlaneTransform> trace_transforms) const {
  const Impl& im = *impl_;
  const bool any_trace = std::any_of(trace_planes.begin(), trace_planes.end(), [](float* p) { return p != nullptr; });
  const exec::Plan& plan = any_trace ? im.traced : im.untraced;
  if (output_planes.size() > plan.output_planes)
    throw std::invalid_argument(concat({"Executor::run: ", std::to_string(output_planes.size()),
                                        " output planes given, the program has ",
                                        std::to_string(plan.output_planes)}));
  if (trace_planes.size() > plan.trace_planes)
    throw std::invalid_argument(concat({"Executor::run: ", std::to_string(trace_planes.size()),
                                        " trace planes given, the program has ",
                                        std::to_string(plan.trace_planes)}));
  if (!trace_transforms.empty() && trace_transforms.size() != trace_planes.size())
    throw std::invalid_argument(concat({"Executor::run: ", std::to_string(trace_transforms.size()),
                                        " trace transforms for ", std::to_string(trace_planes.size()),
                                        " trace planes"}));
  auto check_input = [&](uint32_t slot) {
    if (slot >= inputs.size() || inputs[slot] == nullptr)
      throw std::invalid_argument(concat({"Executor::run: input ", im.input_name(slot), " is read but not given"}));
  };
  for (uint32_t s : plan.inputs_read) check_input(s);
  for (uint32_t s : plan.uniforms_read) check_input(s);
  if (count == 0) return;

  // Scalars once per run: constants, uniforms, and every op over them (C library math).
  std::vector<uint32_t> scalars(plan.num_scalars);
  for (size_t i = 0; i < plan.scalar_steps.size(); ++i) {
    const exec::ScalarStep& step = plan.scalar_steps[i];
    switch (step.kind) {
      case exec::ScalarStep::Constant: scalars[i] = step.value; break;
      case exec::ScalarStep::Uniform: scalars[i] = *static_cast<const uint32_t*>(inputs[step.value]); break;
      case exec::ScalarStep::Compute: {
        Value a{step.num_args > 0 ? scalars[step.args[0]] : 0u}, b{step.num_args > 1 ? scalars[step.args[1]] : 0u},
            c{step.num_args > 2 ? scalars[step.args[2]] : 0u};
        scalars[i] = eval_op(step.op, step.type, step.arg_type, a, b, c).bits;
        break;
      }
    }
  }

  auto plane_of = [&](const exec::PlaneWrite& w) -> float* {
    if (w.output) return w.plane < output_planes.size() ? output_planes[w.plane] : nullptr;
    return w.plane < trace_planes.size() ? trace_planes[w.plane] : nullptr;
  };
  auto transform_of = [&](const exec::PlaneWrite& w) -> const PlaneTransform* {
    return w.output || trace_transforms.empty() ? nullptr : &trace_transforms[w.plane];
  };

  const int which = &plan == &im.traced ? 0 : 1;
  const size_t chunk = im.chunk[which], stride = im.stride[which];
  const size_t num_chunks = (count + chunk - 1) / chunk;
  const uint64_t run_id = ++im.runs;

  auto run_chunk = [&](Workspace& ws, size_t start, size_t n) {
    for (const exec::DirectWrite& dw : plan.direct_writes) {
      float* dst = plane_of(dw.to);
      if (!dst) continue;
      const PlaneTransform* t = transform_of(dw.to);
      if (dw.from.kind == exec::Location::Scalar) fill_plane(dw.to.type, scalars[dw.from.index], dst + start, n, t);
      else write_plane(dw.to.type, static_cast<const uint32_t*>(inputs[dw.from.index]) + start, dst + start, n, t);
    }
    if (ws.run_id != run_id) {
      std::copy(scalars.begin(), scalars.end(), ws.scalars.begin());
      ws.run_id = run_id;
    }
    BoundPlan& b = ws.bound[which];
    if (b.plan != &plan) bind(b, plan, ws, stride);
    BoundInstruction* const bound = b.instructions.data();
    if (b.n != n || b.textures != textures) {
      for (BoundInstruction& bi : b.instructions) {
        bi.k.n = n;
        bi.k.textures = textures;
      }
      b.n = n;
      b.textures = textures;
    }
    for (const InputArg& ia : b.input_args)
      bound[ia.instruction].k.arg[ia.arg] = static_cast<const uint32_t*>(inputs[ia.input]) + start;
    // Everything the loop touches in locals: the kernels are opaque calls, after which
    // anything reachable through a captured reference would have to be reloaded.
    const exec::Skip* const skips = plan.skips.data();
    const exec::PlaneWrite* const writes = plan.writes.data();
    uint8_t* const flags = ws.flags.data();
    const size_t m = plan.instructions.size();
    for (size_t pos = 0; pos < m;) {
      const exec::Skip sk = skips[pos];
      if (sk.flag >= 0 && !flags[sk.flag]) {
        pos = sk.to;
        continue;
      }
      const BoundInstruction& bi = bound[pos];
      const uint32_t* dst = static_cast<const uint32_t*>(bi.k.dst);
      if (bi.zero_flag >= 0 && !flags[bi.zero_flag]) {  // And with an all-false operand
        if (!bi.zero_unread) std::memset(bi.k.dst, 0, n * sizeof(uint32_t));
        if (bi.sets_flag >= 0) flags[bi.sets_flag] = 0;
      } else {
        bi.kernel(bi.k);
        if (bi.sets_flag >= 0) flags[bi.sets_flag] = any_true(dst, n);
      }
      for (uint32_t w = 0; w < bi.num_writes; ++w) {
        const exec::PlaneWrite& pw = writes[bi.first_write + w];
        if (float* plane = plane_of(pw)) write_plane(pw.type, dst, plane + start, n, transform_of(pw));
      }
      ++pos;
    }
    end_of_plane_writes();
  };

  auto run_chunks = [&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, num_chunks, 1), [&](const tbb::blocked_range<size_t>& r) {
      Workspace& ws = im.workspaces->local();
      for (size_t c = r.begin(); c != r.end(); ++c) {
        const size_t start = c * chunk;
        run_chunk(ws, start, std::min(chunk, count - start));
      }
    });
  };
  // Called from an arena of the same size (the renderer's, whose other phases run between
  // these calls), the chunks run there: entering a second arena made its worker threads
  // leave the first one on every call, and the renderer's next phase then ran on one
  // thread while they came back.
  if (tbb::this_task_arena::max_concurrency() == im.arena->max_concurrency()) run_chunks();
  else im.arena->execute(run_chunks);
}

}  // namespace st
