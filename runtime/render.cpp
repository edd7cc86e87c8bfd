#include "runtime/render.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <mutex>
#include <stdexcept>

#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "compiler/shader_inputs.h"
#include "runtime/executor.h"
#include "runtime/geometry.h"
#include "runtime/rng.h"
#include "runtime/texture.h"

namespace st {

namespace {

// The per-pixel values the renderer can supply, one plane each.
enum Field : int {
  kFragX, kFragY,
  kQuadX, kQuadY,  // the pixel's place in its 2x2 quad (compiler/ir.h, InputKind::QuadParity)
  kOriginX, kOriginY, kOriginZ,
  kDirX, kDirY, kDirZ,
  kHitMask,
  kPosX, kPosY, kPosZ,
  kNormalX, kNormalY, kNormalZ,
  kU, kV,
  kDistance,
  kLightX, kLightY, kLightZ,
  kFieldCount
};

// The shader inputs' planes follow compiler/shader_inputs.h's order, after the fragment
// coordinate and the quad parity (docs/ARCHITECTURE.md §3).
constexpr int kFirstInputField = kOriginX;
constexpr int input_field(const char* name) { return kFirstInputField + per_pixel_input_offset(name); }
static_assert(input_field("rayOrigin") == kOriginX && input_field("rayDir") == kDirX &&
                  input_field("hitMask") == kHitMask && input_field("hitPosition") == kPosX &&
                  input_field("hitNormal") == kNormalX && input_field("hitUV") == kU &&
                  input_field("hitDistance") == kDistance && input_field("lightDir") == kLightX &&
                  input_field("lightDir") + 3 == kFieldCount,
              "Field must list compiler/shader_inputs.h's inputs in its order");

bool is_hit_field(int f) { return f >= kHitMask && f <= kDistance; }

constexpr const char* kComponentNames = "xyzw";

// Rows of the window per executor call: enough samples to keep every thread busy, few
// enough to keep the per-pixel input planes small.
// Automatic passes are whole bands of kTile rows where the window allows.
constexpr int kTile = 16;
constexpr double kTiledSkippableShare = 0.25;
size_t pass_rows(const RenderRequest& r) {
  const size_t w = size_t(std::max(1, r.width)), h = size_t(std::max(1, r.height));
  size_t rows = r.rows_per_pass > 0 ? size_t(r.rows_per_pass) : std::max<size_t>(1, 65536 / w);
  if (r.rows_per_pass <= 0 && rows > size_t(kTile)) rows = rows / kTile * kTile;
  return std::min(rows, h);
}

}  // namespace

struct Renderer::Impl {
  Program program;
  SceneSettings scene;
  SceneGeometry geometry;
  ImageTextureSampler textures;
  std::vector<int> slot_field;  // per input slot: a Field, or -1 for a uniform
  std::vector<int> used_fields;
  bool needs_hits = false;
  // Per executor output plane: 0..2 colour, 3 + i aux plane i, -1 not wanted (alpha).
  std::vector<int> plane_role;
  std::vector<std::string> aux_names;

  // Per-render working planes (per-pixel inputs; spp > 1 scratch and sums), kept between
  // renders so that a loop over tiles or frames does not fault in fresh pages each time.
  // One set per render in flight.
  struct Buffers {
    std::vector<float> fields, scratch;
    std::vector<double> sums;
  };
  mutable std::mutex buffers_mutex;
  mutable std::vector<std::unique_ptr<Buffers>> free_buffers;
  std::unique_ptr<Buffers> take_buffers() const {
    std::lock_guard lock(buffers_mutex);
    if (free_buffers.empty()) return std::make_unique<Buffers>();
    std::unique_ptr<Buffers> b = std::move(free_buffers.back());
    free_buffers.pop_back();
    return b;
  }
  void give_back(std::unique_ptr<Buffers> b) const {
    std::lock_guard lock(buffers_mutex);
    free_buffers.push_back(std::move(b));
  }

  mutable std::mutex executors_mutex;
  mutable std::map<std::pair<int, size_t>, std::unique_ptr<Executor>> executors;

  // One arena per thread count, kept: the executor runs its chunks in the caller's arena
  // when the sizes match (executor.cpp), so input filling, execution and untiling share
  // the same worker threads, and no render pays for an arena's start.
  mutable std::mutex arenas_mutex;
  mutable std::map<int, std::unique_ptr<tbb::task_arena>> arenas;
  tbb::task_arena& arena(int threads) const {
    std::lock_guard lock(arenas_mutex);
    auto& a = arenas[threads];
    if (!a) a = std::make_unique<tbb::task_arena>(std::min(threads, tbb::info::default_concurrency()));
    return *a;
  }

  Impl(const Program& p, const SceneSettings& s) : program(p), scene(s), geometry(s.geometry), textures(s.textures) {}

  const Executor& executor(int threads, size_t chunk) const {
    std::lock_guard lock(executors_mutex);
    auto& e = executors[{threads, chunk}];
    if (!e) {
      ExecutorOptions options;
      options.threads = threads;
      if (chunk > 0) options.chunk = chunk;
      e = std::make_unique<Executor>(program, options);
    }
    return *e;
  }

  double uniform_value(const InputSlot& slot, const RenderRequest& r) const {
    const std::string& n = slot.name;
    const int c = slot.component;
    if (n == "iResolution") return c == 0 ? r.image_width : c == 1 ? r.image_height : 1.0;
    if (n == "iTime") return r.time;
    if (n == "iTimeDelta") return 1.0 / 60.0;
    if (n == "iFrameRate") return 60.0;
    if (n == "iFrame") return r.frame;
    if (n == "iMouse") return 0.0;
    if (n.rfind("iChannelResolution[", 0) == 0) {
      const int ch = n.size() > 19 ? n[19] - '0' : -1;
      const Texture& t = textures.texture(ch);
      return c == 0 ? t.width() : c == 1 ? t.height() : 1.0;
    }
    throw std::logic_error("unknown uniform " + n);  // excluded by the constructor
  }

  static bool known_uniform(const std::string& n) {
    if (n == "iResolution" || n == "iTime" || n == "iTimeDelta" || n == "iFrameRate" || n == "iFrame" ||
        n == "iMouse")
      return true;
    return n.size() == 21 && n.rfind("iChannelResolution[", 0) == 0 && n[19] >= '0' && n[19] <= '3' && n[20] == ']';
  }
};

Renderer::Renderer(const Program& program, const SceneSettings& scene)
    : impl_(std::make_unique<Impl>(program, scene)) {
  Impl& m = *impl_;
  bool field_used[kFieldCount] = {};
  for (const InputSlot& slot : m.program.inputs) {
    int field = -1;
    switch (slot.kind) {
      case InputKind::Uniform:
        if (!Impl::known_uniform(slot.name))
          throw std::runtime_error("shader reads uniform '" + slot.name + "', which the renderer does not provide");
        break;
      case InputKind::FragCoord:
        if (slot.component > 1) throw std::runtime_error("fragCoord has only components x and y");
        field = slot.component == 0 ? kFragX : kFragY;
        break;
      case InputKind::QuadParity:
        if (slot.component > 1) throw std::runtime_error("quadParity has only components x and y");
        field = slot.component == 0 ? kQuadX : kQuadY;
        break;
      case InputKind::PerPixel: {
        const PerPixelInput* known = find_per_pixel_input(slot.name);
        if (!known || slot.component < 0 || slot.component >= known->components)
          throw std::runtime_error("shader declares per-pixel input '" + slot.name +
                                   "', which the renderer does not provide (known: " + per_pixel_input_names() + ")");
        field = kFirstInputField + per_pixel_input_offset(slot.name) + slot.component;
        break;
      }
    }
    if (field >= 0 && slot.type != Type::F32)
      throw std::runtime_error("per-pixel input '" + slot.name + "' must be float-typed");
    m.slot_field.push_back(field);
    if (field >= 0) field_used[field] = true;
  }
  for (int f = 0; f < kFieldCount; ++f)
    if (field_used[f]) {
      m.used_fields.push_back(f);
      m.needs_hits |= is_hit_field(f);
    }
  for (int ch : m.program.textures_used)
    if (ch < 0 || ch > 3 || !m.textures.bound(ch))
      throw std::runtime_error("shader samples iChannel" + std::to_string(ch) + " but no texture is bound to it");

  if (m.program.outputs.empty() || m.program.outputs[0].components.size() < 3)
    throw std::runtime_error("program has no fragColor output");
  for (size_t o = 0; o < m.program.outputs.size(); ++o) {
    const Output& out = m.program.outputs[o];
    for (size_t c = 0; c < out.components.size(); ++c) {
      if (o == 0) {
        m.plane_role.push_back(c < 3 ? int(c) : -1);
        continue;
      }
      m.plane_role.push_back(3 + int(m.aux_names.size()));
      m.aux_names.push_back(out.components.size() == 1 ? out.name
                                                       : out.name + "." + kComponentNames[std::min<size_t>(c, 3)]);
    }
  }
}

Renderer::~Renderer() = default;

std::vector<float> Renderer::pixel_hits(const RenderRequest& r) const {
  const Impl& m = *impl_;
  if (!m.needs_hits) return {};
  const int w = r.width, h = r.height;
  std::vector<float> hits(size_t(w) * h);
  const glm::mat3 rotation = r.camera.rotation();
  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& range) {
    std::vector<float> sx(static_cast<size_t>(w)), sy(static_cast<size_t>(w)), dir(3 * static_cast<size_t>(w));
    for (int ry = range.begin(); ry != range.end(); ++ry) {
      for (int rx = 0; rx < w; ++rx) sx[size_t(rx)] = float(r.x0 + rx), sy[size_t(rx)] = float(r.y0 + ry);
      float* d[3] = {dir.data(), dir.data() + w, dir.data() + 2 * size_t(w)};
      r.camera.ray_directions(sx.data(), sy.data(), size_t(w), r.image_width, r.image_height, rotation, d[0], d[1], d[2]);
      SceneGeometry::HitPlanes planes;
      planes.mask = hits.data() + size_t(ry) * w;
      m.geometry.intersect_rays(r.camera.position, d[0], d[1], d[2], size_t(w), planes);
    }
  });
  return hits;
}

size_t Renderer::estimated_frame_bytes(const RenderRequest& r) const {
  const size_t n = size_t(std::max(0, r.width)) * size_t(std::max(0, r.height));
  const size_t results = 3 + impl_->aux_names.size();
  size_t planes = results;
  if (r.trace) planes += impl_->program.trace.size();
  if (r.jitter_channels && r.spp == 1) planes += 2;
  // Per-pass buffers: input planes, and for spp > 1 float scratch + double sums.
  const size_t pass = pass_rows(r) * size_t(std::max(0, r.width));
  const size_t pass_bytes = pass * (kFieldCount * sizeof(float) + (r.spp > 1 ? results * (sizeof(float) + sizeof(double)) : 0));
  return n * planes * sizeof(float) + pass_bytes;
}

Frame Renderer::render(const RenderRequest& r) const {
  Frame f;
  render_into(r, f);
  return f;
}

void Renderer::render_into(const RenderRequest& r, Frame& f) const {
  const Impl& m = *impl_;
  if (r.width <= 0 || r.height <= 0 || r.image_width <= 0 || r.image_height <= 0)
    throw std::invalid_argument("render: image and window sizes must be positive");
  if (r.spp < 1) throw std::invalid_argument("render: spp must be at least 1");
  if (r.trace && r.spp > 1) throw std::invalid_argument("render: a trace needs spp = 1");
  if (!(r.sigma >= 0) || !std::isfinite(r.sigma)) throw std::invalid_argument("render: sigma must be finite and >= 0");

  const int w = r.width, h = r.height;
  const size_t n = size_t(w) * h;
  const size_t aux_count = m.aux_names.size();
  const size_t trace_count = r.trace ? m.program.trace.size() : 0;
  const bool external_trace = !r.trace_destinations.empty();
  if (external_trace && r.trace_destinations.size() != trace_count)
    throw std::invalid_argument("render: " + std::to_string(r.trace_destinations.size()) + " trace destinations for " +
                                std::to_string(trace_count) + " trace channels");
  if (!r.trace_transforms.empty() && r.trace_transforms.size() != trace_count)
    throw std::invalid_argument("render: " + std::to_string(r.trace_transforms.size()) + " trace transforms for " +
                                std::to_string(trace_count) + " trace channels");
  const bool single = r.spp == 1;
  // Every element of every plane is written below (the executor writes each output and
  // trace plane in full; jitter is drawn for every pixel), so a reused frame is only
  // resized, never cleared: no zero-fill pass over what may be gigabytes of trace.
  f.width = w;
  f.height = h;
  f.color.resize(3 * n);
  f.aux_names = m.aux_names;
  f.aux.resize(aux_count * n);
  f.trace.resize(external_trace ? 0 : trace_count * n);
  f.jitter.resize(r.jitter_channels && single ? 2 * n : 0);

  const int rows = int(pass_rows(r));
  const size_t max_pass = size_t(rows) * w;
  const size_t result_planes = 3 + aux_count;

  std::vector<uint32_t> uniforms(m.program.inputs.size());
  for (size_t s = 0; s < m.program.inputs.size(); ++s)
    if (m.slot_field[s] < 0) uniforms[s] = input_bits(m.uniform_value(m.program.inputs[s], r), m.program.inputs[s].type);
  struct BuffersLease {
    const Impl& m;
    std::unique_ptr<Impl::Buffers> b;
    ~BuffersLease() { m.give_back(std::move(b)); }
  } lease{m, m.take_buffers()};
  std::vector<float>& fields = lease.b->fields;
  fields.resize(size_t(kFieldCount) * max_pass);  // fully written by fill_inputs where read
  auto field_plane = [&](int field) { return fields.data() + size_t(field) * max_pass; };
  std::vector<const void*> inputs(m.program.inputs.size());
  for (size_t s = 0; s < inputs.size(); ++s)
    inputs[s] = m.slot_field[s] < 0 ? static_cast<const void*>(&uniforms[s]) : field_plane(m.slot_field[s]);

  std::vector<float>& scratch = lease.b->scratch;
  std::vector<double>& sums = lease.b->sums;
  // Without a trace, the executor sees a pass's pixels in tiles of kTile x kTile (tile after
  // tile, row-major inside each): a chunk of lanes is then a compact patch of the image,
  // whose lanes tend to leave a loop together, so guarded work is skipped more often
  // (Mesa's early loop exit works on 2D pixel groups too). Results are per lane, so the
  // order changes no value; the few result planes are put back in row order after each
  // pass. With a trace, lanes stay in row order: the trace planes are written in place;
  // and so they do for programs with little skippable work, which would only pay the
  // reorder (bench_render_vs_llvmpipe --plain-only prints both: the loop-heavy conformance
  // shaders gain, those with little skippable work lose).
  const bool tiled = trace_count == 0 && m.executor(r.threads, r.chunk).skippable_share() >= kTiledSkippableShare;
  scratch.resize(single && !tiled ? 0 : result_planes * max_pass);  // written by the executor
  sums.resize(single ? 0 : result_planes * max_pass);     // cleared per pass below
  std::vector<float*> outputs(m.plane_role.size());
  std::vector<float*> traces(trace_count);

  const glm::mat3 rotation = r.camera.rotation();
  const glm::vec3 light = glm::normalize(m.scene.light_dir);
  bool field_used[kFieldCount] = {};
  for (int fld : m.used_fields) field_used[fld] = true;
  const bool need_rays = m.needs_hits || field_used[kDirX] || field_used[kDirY] || field_used[kDirZ];

  // Fills the input planes for rows [row0, row0 + count_rows) of the window, sample k.
  // Lane of pass pixel (rx, ry) in a pass of count_rows rows.
  auto lane_of = [&](int rx, int ry, int count_rows) -> size_t {
    if (!tiled) return size_t(ry) * w + rx;
    const int tr = ry / kTile, tc = rx / kTile;
    const int th = std::min(kTile, count_rows - tr * kTile), tw = std::min(kTile, w - tc * kTile);
    return size_t(tr) * kTile * w + size_t(tc) * kTile * th + size_t(ry - tr * kTile) * tw + size_t(rx - tc * kTile);
  };
  // Result planes p < planes back in row order: a tile's row is a run of consecutive lanes,
  // and copy_run(p, lane, d, run) writes the values of lanes [lane, lane + run) of plane p
  // to d (a whole run per call, so the single-sample case is one memcpy).
  auto untile = [&](int count_rows, size_t planes, auto&& dst_plane, auto&& copy_run) {
    tbb::parallel_for(tbb::blocked_range<int>(0, count_rows), [&](const tbb::blocked_range<int>& range) {
      for (size_t p = 0; p < planes; ++p) {
        float* dst = dst_plane(p);
        for (int ry = range.begin(); ry != range.end(); ++ry)
          for (int x0 = 0; x0 < w; x0 += kTile)
            copy_run(p, lane_of(x0, ry, count_rows), dst + size_t(ry) * w + x0, std::min(kTile, w - x0));
      }
    });
  };
  auto fill_inputs = [&](int row0, int count_rows, uint32_t k, float* jitter_n1, float* jitter_n2) {
    tbb::parallel_for(tbb::blocked_range<int>(0, count_rows), [&](const tbb::blocked_range<int>& range) {
      std::vector<float> row_n1(static_cast<size_t>(w)), row_n2(static_cast<size_t>(w));
      std::vector<float> row_rays(need_rays ? 5 * static_cast<size_t>(w) : 0);  // sx, sy, direction
      for (int ry = range.begin(); ry != range.end(); ++ry) {
        const int y = r.y0 + row0 + ry;
        float* n1 = jitter_n1 ? jitter_n1 + size_t(ry) * w : row_n1.data();
        float* n2 = jitter_n2 ? jitter_n2 + size_t(ry) * w : row_n2.data();
        // sigma = 0 (pixel centres) without jitter planes: the draws would be multiplied by
        // zero (fma(0, n, a) = a for these a, all nonzero or +0), so none are drawn; row_n1
        // and row_n2 stay zero.
        if (jitter_n1 || jitter_n2 || r.sigma != 0.0f) sample_jitter_row(r.seed, r.frame, r.x0, y, w, k, n1, n2);
        // fragCoord and the constant fields, run by run (a tile's row, or the whole row):
        // plain loops that vectorise. Explicit fma: the values are then the same whatever
        // the compiler contracts. GLSL convention: pixel centres at +0.5, y up (render.h).
        const float frag_y0 = float(r.image_height - y) - 0.5f;
        for (int x0 = 0; x0 < w;) {
          const int run = tiled ? std::min(kTile, w - x0) : w;
          const size_t base = lane_of(x0, ry, count_rows);
          if (field_used[kFragX]) {
            float* dst = field_plane(kFragX) + base;
            for (int i = 0; i < run; ++i) dst[i] = std::fma(r.sigma, n1[x0 + i], float(r.x0 + x0 + i) + 0.5f);
          }
          if (field_used[kFragY]) {
            float* dst = field_plane(kFragY) + base;
            for (int i = 0; i < run; ++i) dst[i] = std::fma(-r.sigma, n2[x0 + i], frag_y0);
          }
          // Quads of the image, not of the window: a tile and the whole frame agree.
          if (field_used[kQuadX]) {
            float* dst = field_plane(kQuadX) + base;
            for (int i = 0; i < run; ++i) dst[i] = float((r.x0 + x0 + i) & 1);
          }
          if (field_used[kQuadY]) std::fill_n(field_plane(kQuadY) + base, run, float((r.image_height - 1 - y) & 1));
          for (int c = 0; c < 3; ++c) {
            if (field_used[kOriginX + c]) std::fill_n(field_plane(kOriginX + c) + base, run, r.camera.position[c]);
            if (field_used[kLightX + c]) std::fill_n(field_plane(kLightX + c) + base, run, light[c]);
          }
          x0 += run;
        }
        if (!need_rays) continue;
        // Rays (and hits) of the whole row in batches, then into the lanes run by run.
        float* sx = row_rays.data() + 0 * size_t(w);
        float* sy = row_rays.data() + 1 * size_t(w);
        float* dir[3] = {row_rays.data() + 2 * size_t(w), row_rays.data() + 3 * size_t(w), row_rays.data() + 4 * size_t(w)};
        for (int rx = 0; rx < w; ++rx) {
          sx[rx] = std::fma(r.sigma, n1[rx], float(r.x0 + rx));
          sy[rx] = std::fma(r.sigma, n2[rx], float(y));
        }
        r.camera.ray_directions(sx, sy, size_t(w), r.image_width, r.image_height, rotation, dir[0], dir[1], dir[2]);
        for (int x0 = 0; x0 < w;) {
          const int run = tiled ? std::min(kTile, w - x0) : w;
          const size_t base = lane_of(x0, ry, count_rows);
          auto plane = [&](int fld) { return field_used[fld] ? field_plane(fld) + base : nullptr; };
          for (int c = 0; c < 3; ++c)
            if (float* d = plane(kDirX + c)) std::copy_n(dir[c] + x0, run, d);
          if (m.needs_hits) {
            SceneGeometry::HitPlanes hits;
            hits.mask = plane(kHitMask);
            for (int c = 0; c < 3; ++c) {
              hits.position[c] = plane(kPosX + c);
              hits.normal[c] = plane(kNormalX + c);
            }
            hits.uv[0] = plane(kU);
            hits.uv[1] = plane(kV);
            hits.distance = plane(kDistance);
            m.geometry.intersect_rays(r.camera.position, dir[0] + x0, dir[1] + x0, dir[2] + x0, size_t(run), hits);
          }
          x0 += run;
        }
      }
    });
  };

  auto work = [&] {
    const Executor& executor = m.executor(r.threads, r.chunk);
    const size_t total_passes = size_t((h + rows - 1) / rows) * size_t(r.spp);
    size_t passes_done = 0;
    for (int row0 = 0; row0 < h; row0 += rows) {
      const int count_rows = std::min(rows, h - row0);
      const size_t count = size_t(count_rows) * w, offset = size_t(row0) * w;
      // Result plane p of this pass: straight into the frame (1 spp) or into scratch.
      auto result_plane = [&](int role) -> float* {
        if (!single || tiled) return scratch.data() + size_t(role) * max_pass;
        return role < 3 ? f.color.data() + size_t(role) * n + offset : f.aux.data() + size_t(role - 3) * n + offset;
      };
      for (size_t p = 0; p < outputs.size(); ++p) outputs[p] = m.plane_role[p] < 0 ? nullptr : result_plane(m.plane_role[p]);
      for (size_t t = 0; t < trace_count; ++t)
        traces[t] = !external_trace             ? f.trace.data() + t * n + offset
                    : r.trace_destinations[t] ? r.trace_destinations[t] + offset
                                              : nullptr;
      if (!single) std::fill(sums.begin(), sums.end(), 0.0);
      for (int k = 0; k < r.spp; ++k) {
        float* n1 = f.jitter.empty() ? nullptr : f.jitter.data() + offset;
        float* n2 = f.jitter.empty() ? nullptr : f.jitter.data() + n + offset;
        fill_inputs(row0, count_rows, uint32_t(k), n1, n2);
        executor.run(count, inputs, outputs, traces, &m.textures, r.trace_transforms);
        if (!single) {
          // Streaming mean: memory is independent of spp. Per-pixel order is fixed (k
          // ascending), so sums are the same for any thread count.
          tbb::parallel_for(tbb::blocked_range<size_t>(0, count, 4096), [&](const tbb::blocked_range<size_t>& rg) {
            for (size_t p = 0; p < result_planes; ++p)
              for (size_t i = rg.begin(); i != rg.end(); ++i) sums[p * max_pass + i] += scratch[p * max_pass + i];
          });
        }
        if (r.progress) r.progress(double(++passes_done) / double(total_passes));
      }
      auto frame_plane = [&](size_t p) {
        return p < 3 ? f.color.data() + p * n + offset : f.aux.data() + (p - 3) * n + offset;
      };
      if (!single) {
        untile(count_rows, result_planes, frame_plane, [&](size_t p, size_t lane, float* d, int run) {
          const double* src = sums.data() + p * max_pass + lane;
          for (int i = 0; i < run; ++i) d[i] = float(src[i] / r.spp);
        });
      } else if (tiled) {
        untile(count_rows, result_planes, frame_plane, [&](size_t p, size_t lane, float* d, int run) {
          std::memcpy(d, scratch.data() + p * max_pass + lane, size_t(run) * sizeof(float));
        });
      }
    }
  };
  if (r.threads > 0) {
    m.arena(r.threads).execute(work);
  } else {
    work();
  }
}

}  // namespace st
