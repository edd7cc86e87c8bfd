// The renderer against its documented conventions (runtime/render.h): every output, aux
// and trace value equals the reference interpreter run on the inputs the conventions
// prescribe; results are bit-identical for any thread count, pass size and chunk size, and
// for any window containing a pixel; multi-sample renders are the plain mean of samples.
#include "runtime/render.h"
#include "runtime/whitening.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include "compiler/compile.h"
#include "compiler/interpreter.h"
#include "compiler/trace_manifest.h"
#include "runtime/executor.h"
#include "runtime/exr_io.h"
#include "runtime/geometry.h"
#include "runtime/rng.h"
#include "runtime/texture.h"

namespace st {
namespace {

namespace fs = std::filesystem;

// Small hand-built programs (independent of the GLSL front end). Only exactly rounded ops
// (no transcendental approximations), so executor and interpreter must agree bit for bit.
struct ProgramMaker {
  Program p;
  GraphBuilder b{p.graph};
  NodeId input(const std::string& name, int component, InputKind kind, Type type = Type::F32) {
    p.inputs.push_back({name, component, kind, type});
    return b.input(uint32_t(p.inputs.size() - 1), type);
  }
  NodeId f(float v) { return b.constant_f32(v); }
  NodeId op(Op o, std::initializer_list<NodeId> args, Type t = Type::F32) { return b.make(o, t, args); }
  void output(const std::string& name, std::vector<NodeId> comps) { p.outputs.push_back({name, std::move(comps), {}}); }
};

// fragColor = (fx / resx, fract(fy * 0.37 + t), fx < 8 ? 1 : 0, 1); aux depth, normal.xyz.
Program screen_program() {
  ProgramMaker m;
  const NodeId fx = m.input("fragCoord", 0, InputKind::FragCoord);
  const NodeId fy = m.input("fragCoord", 1, InputKind::FragCoord);
  const NodeId rx = m.input("iResolution", 0, InputKind::Uniform);
  const NodeId t = m.input("iTime", 0, InputKind::Uniform);
  const NodeId frame = m.input("iFrame", 0, InputKind::Uniform, Type::I32);
  const NodeId r = m.op(Op::Div, {fx, rx});
  const NodeId g = m.op(Op::Fract, {m.op(Op::Add, {m.op(Op::Mul, {fy, m.f(0.37f)}), t})});
  const NodeId cond = m.op(Op::Lt, {fx, m.f(8.0f)}, Type::Bool);
  const NodeId bl = m.op(Op::Select, {cond, m.f(1.0f), m.f(0.0f)});
  const NodeId depth = m.op(Op::Add, {m.op(Op::Mul, {fx, fy}), m.op(Op::Convert, {frame})});
  m.output("fragColor", {r, g, bl, m.f(1.0f)});
  m.output("depth", {depth});
  m.output("normal", {fy, fx, m.op(Op::Sub, {fx, fy})});
  m.p.trace = {r, m.op(Op::Mul, {fy, m.f(0.37f)}), g, cond, depth};
  return std::move(m.p);
}

// Reads every per-pixel input of docs/ARCHITECTURE.md §3.
Program geometry_program() {
  ProgramMaker m;
  auto in = [&](const char* name, int c) { return m.input(name, c, InputKind::PerPixel); };
  const NodeId mask = in("hitMask", 0), u = in("hitUV", 0), v = in("hitUV", 1), dist = in("hitDistance", 0);
  const NodeId dz = in("rayDir", 2), oz = in("rayOrigin", 2), nz = in("hitNormal", 2), px = in("hitPosition", 0);
  const NodeId ly = in("lightDir", 1), dx = in("rayDir", 0), py = in("hitPosition", 1);
  m.output("fragColor", {m.op(Op::Mul, {mask, m.op(Op::Fract, {u})}), m.op(Op::Fract, {v}), m.op(Op::Add, {dz, ly})});
  m.p.trace = {mask, u, v, dist, dz, oz, nz, px, ly, dx, py};
  return std::move(m.p);
}

float as_float(const Program& p, NodeId id, const std::vector<Value>& vals) {
  const Value v = vals[id];
  switch (p.graph[id].type) {
    case Type::F32: return v.as_f();
    case Type::I32: return float(v.as_i());
    case Type::U32: return float(v.as_u());
    case Type::Bool: return v.as_b() ? 1.0f : 0.0f;
  }
  return 0;
}

// The inputs render.h promises for sample k of image pixel (x, y).
std::vector<Value> documented_inputs(const Program& p, const SceneSettings& scene, const SceneGeometry& geometry,
                                     const RenderRequest& r, int x, int y, uint32_t k,
                                     const ImageTextureSampler* textures = nullptr) {
  const NormalPair j = sample_jitter(r.seed, r.frame, pixel_index(x, y), k);
  const float sx = std::fma(r.sigma, j.n1, float(x)), sy = std::fma(r.sigma, j.n2, float(y));
  const glm::vec3 dir = r.camera.ray_direction(sx, sy, r.image_width, r.image_height);
  const RayHit hit = geometry.intersect(r.camera.position, dir);
  const glm::vec3 light = glm::normalize(scene.light_dir);
  std::vector<Value> in;
  for (const InputSlot& s : p.inputs) {
    const int c = s.component;
    const std::string& n = s.name;
    if (n == "fragCoord") in.push_back(Value::f(c == 0 ? std::fma(r.sigma, j.n1, float(x) + 0.5f)
                                                       : std::fma(-r.sigma, j.n2, float(r.image_height - y) - 0.5f)));
    else if (n == "iResolution") in.push_back(Value::f(c == 0 ? float(r.image_width) : c == 1 ? float(r.image_height) : 1.0f));
    else if (n == "iTime") in.push_back(Value::f(r.time));
    else if (n == "iFrame") in.push_back(Value::i(r.frame));
    else if (n == "iChannelResolution[0]") in.push_back(Value::f(c == 0 ? float(textures->texture(0).width()) : c == 1 ? float(textures->texture(0).height()) : 1.0f));
    else if (n == "rayOrigin") in.push_back(Value::f(r.camera.position[c]));
    else if (n == "rayDir") in.push_back(Value::f(dir[c]));
    else if (n == "lightDir") in.push_back(Value::f(light[c]));
    else if (n == "hitMask") in.push_back(Value::f(hit.hit ? 1.0f : 0.0f));
    else if (n == "hitPosition") in.push_back(Value::f(hit.position[c]));
    else if (n == "hitNormal") in.push_back(Value::f(hit.normal[c]));
    else if (n == "hitUV") in.push_back(Value::f(hit.uv[c]));
    else if (n == "hitDistance") in.push_back(Value::f(hit.distance));
    else ADD_FAILURE() << "test does not know input " << n;
  }
  return in;
}

void expect_bitwise(float a, float b, const std::string& what) {
  EXPECT_EQ(std::memcmp(&a, &b, 4), 0) << what << ": " << a << " vs " << b;
}

// Every colour, aux and trace value of `f` against the interpreter at the documented inputs.
void expect_matches_interpreter(const Program& p, const SceneSettings& scene, const RenderRequest& r, const Frame& f,
                                const ImageTextureSampler* textures = nullptr) {
  const size_t n = size_t(f.width) * f.height;
  TextureLookup lookup = [&](int ch, int comp, float u, float v, float lod, bool fetch) {
    float o = 0;
    if (fetch) textures->fetch(ch, comp, &u, &v, &lod, 1, &o);
    else textures->sample(ch, comp, &u, &v, &lod, 1, &o);
    return o;
  };
  const SceneGeometry geometry(scene.geometry);
  for (int wy = 0; wy < f.height; ++wy)
    for (int wx = 0; wx < f.width; ++wx) {
      const size_t i = size_t(wy) * f.width + wx;
      const int x = r.x0 + wx, y = r.y0 + wy;
      const auto vals =
          interpret(p.graph, documented_inputs(p, scene, geometry, r, x, y, 0, textures), textures ? lookup : TextureLookup{});
      const std::string at = "pixel (" + std::to_string(x) + ", " + std::to_string(y) + ")";
      for (size_t c = 0; c < 3; ++c) expect_bitwise(f.color[c * n + i], as_float(p, p.outputs[0].components[c], vals), at + " colour");
      size_t a = 0;
      for (size_t o = 1; o < p.outputs.size(); ++o)
        for (NodeId id : p.outputs[o].components) expect_bitwise(f.aux[a++ * n + i], as_float(p, id, vals), at + " aux");
      for (size_t t = 0; t < p.trace.size(); ++t) expect_bitwise(f.trace[t * n + i], as_float(p, p.trace[t], vals), at + " trace");
      if (!f.jitter.empty()) {
        const NormalPair j = sample_jitter(r.seed, r.frame, pixel_index(x, y), 0);
        expect_bitwise(f.jitter[i], j.n1, at + " n1");
        expect_bitwise(f.jitter[n + i], j.n2, at + " n2");
      }
    }
}

RenderRequest small_request() {
  RenderRequest r;
  r.image_width = 40;
  r.image_height = 30;
  r.x0 = 5, r.y0 = 3, r.width = 13, r.height = 9;
  r.seed = 7;
  r.frame = 2;
  r.time = 1.5f;
  return r;
}

void expect_frames_identical(const Frame& a, const Frame& b) {
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  EXPECT_EQ(a.aux_names, b.aux_names);
  for (auto [x, y] : {std::pair{&a.color, &b.color}, {&a.aux, &b.aux}, {&a.trace, &b.trace}, {&a.jitter, &b.jitter}}) {
    ASSERT_EQ(x->size(), y->size());
    EXPECT_EQ(0, std::memcmp(x->data(), y->data(), x->size() * sizeof(float)));
  }
}

TEST(Render, EveryPlaneMatchesTheInterpreterAtTheDocumentedInputs) {
  const Program p = screen_program();
  Renderer renderer(p, SceneSettings{});
  const RenderRequest r = small_request();
  const Frame f = renderer.render(r);
  EXPECT_EQ(f.aux_names, (std::vector<std::string>{"depth", "normal.x", "normal.y", "normal.z"}));
  ASSERT_EQ(f.trace.size(), p.trace.size() * 13 * 9);
  ASSERT_EQ(f.jitter.size(), 2u * 13 * 9);
  expect_matches_interpreter(p, SceneSettings{}, r, f);
}

TEST(Render, SigmaZeroPutsFragCoordAtPixelCentresYUp) {
  ProgramMaker m;
  const NodeId fx = m.input("fragCoord", 0, InputKind::FragCoord), fy = m.input("fragCoord", 1, InputKind::FragCoord);
  m.output("fragColor", {fx, fy, fx});
  Renderer renderer(m.p, SceneSettings{});
  RenderRequest r;
  r.image_width = r.width = 4;
  r.image_height = r.height = 3;
  r.sigma = 0;
  const Frame f = renderer.render(r);
  EXPECT_EQ(f.color[0], 0.5f);       // top-left: (0.5, 2.5)
  EXPECT_EQ(f.color[12 + 0], 2.5f);
  EXPECT_EQ(f.color[11], 3.5f);      // bottom-right: (3.5, 0.5)
  EXPECT_EQ(f.color[12 + 11], 0.5f);
  // Without jitter planes no draws are made at sigma 0 (render.cpp): the same picture; with
  // them, the planes still hold the sample's draws.
  r.jitter_channels = false;
  EXPECT_EQ(renderer.render(r).color, f.color);
  r.jitter_channels = true;
  const Frame with_planes = renderer.render(r);
  EXPECT_EQ(with_planes.color, f.color);
  ASSERT_EQ(with_planes.jitter.size(), 2u * 12);
  EXPECT_EQ(with_planes.jitter[5], sample_jitter(r.seed, r.frame, pixel_index(1, 1), 0).n1);  // pixel (1, 1)
  EXPECT_NE(with_planes.jitter[5], 0.0f);
}

// The sub-pixel offsets the shader sees: fragCoord minus the pixel centre over a 200x200
// image is sigma * N(0, 1) per axis. 40k samples per axis: the standard error of the mean
// is 0.3/200 = 0.0015 and of the standard deviation about 0.0011, so the tolerances are
// over 4 standard errors; the two axes are uncorrelated.
TEST(Render, JitterOfFragCoordHasMeanZeroAndSigmaPointThree) {
  ProgramMaker m;
  const NodeId fx = m.input("fragCoord", 0, InputKind::FragCoord), fy = m.input("fragCoord", 1, InputKind::FragCoord);
  m.output("fragColor", {fx, fy, fx});
  Renderer renderer(m.p, SceneSettings{});
  RenderRequest r;
  r.image_width = r.width = r.image_height = r.height = 200;
  r.sigma = 0.3f;
  r.seed = 99;
  r.trace = false;
  const Frame f = renderer.render(r);
  const size_t n = 200 * 200;
  double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  for (int y = 0; y < 200; ++y)
    for (int x = 0; x < 200; ++x) {
      const size_t i = size_t(y) * 200 + x;
      const double dx = f.color[i] - (x + 0.5), dy = f.color[n + i] - (200 - y - 0.5);
      sx += dx, sy += dy, sxx += dx * dx, syy += dy * dy, sxy += dx * dy;
    }
  EXPECT_NEAR(sx / n, 0.0, 0.006);
  EXPECT_NEAR(sy / n, 0.0, 0.006);
  EXPECT_NEAR(std::sqrt(sxx / n), 0.3, 0.005);
  EXPECT_NEAR(std::sqrt(syy / n), 0.3, 0.005);
  EXPECT_NEAR(sxy / n / 0.09, 0.0, 0.03);
}

// The whole 40x30 image of a plane, looking slightly down: the horizon crosses the image.
RenderRequest horizon_request() {
  RenderRequest r = small_request();
  r.camera.position = {1, 2, 10};
  r.camera.angles = {1.87f, 0.0f, 0.3f};
  r.x0 = 0, r.y0 = 0, r.width = 40, r.height = 30;
  return r;
}

TEST(Render, PlaneGeometryInputsMatchTheInterpreter) {
  const Program p = geometry_program();
  SceneSettings scene;
  scene.geometry.kind = GeometryKind::Plane;
  const RenderRequest r = horizon_request();
  Renderer renderer(p, scene);
  const Frame f = renderer.render(r);
  expect_matches_interpreter(p, scene, r, f);
  double hits = 0;
  for (size_t i = 0; i < 40 * 30; ++i) hits += f.trace[i];
  EXPECT_GT(hits, 0);
  EXPECT_LT(hits, 40 * 30);
}

// pixel_hits is the hitMask the shader reads at the pixel centres (sigma 0); a shader that
// reads no hit field has none.
TEST(Render, PixelHitsAreTheHitMaskAtThePixelCentres) {
  const Program p = geometry_program();
  SceneSettings scene;
  scene.geometry.kind = GeometryKind::Plane;
  RenderRequest r = horizon_request();
  r.x0 = 3, r.y0 = 2;  // a window that is not the image
  r.sigma = 0;
  Renderer renderer(p, scene);
  const Frame f = renderer.render(r);
  const std::vector<float> hits = renderer.pixel_hits(r);
  ASSERT_EQ(hits.size(), size_t(40 * 30));
  size_t hit_count = 0;
  for (size_t i = 0; i < hits.size(); ++i) {
    ASSERT_EQ(hits[i], f.trace[i]) << "pixel " << i;  // trace entry 0 is hitMask
    hit_count += hits[i] == 1.0f;
  }
  EXPECT_GT(hit_count, 0u);
  EXPECT_LT(hit_count, hits.size());
  EXPECT_TRUE(Renderer(screen_program(), SceneSettings{}).pixel_hits(r).empty());
}

TEST(Render, SphereGeometryInputsMatchTheInterpreter) {
  const Program p = geometry_program();
  SceneSettings scene;
  scene.geometry.kind = GeometryKind::Sphere;
  scene.geometry.sphere_center = {0, 0, 5};
  scene.geometry.sphere_radius = 1.5f;
  RenderRequest r = small_request();
  r.x0 = 0, r.y0 = 0, r.width = 40, r.height = 30;
  Renderer renderer(p, scene);
  const Frame f = renderer.render(r);
  expect_matches_interpreter(p, scene, r, f);
  EXPECT_EQ(f.trace[15 * 40 + 20], 1.0f);  // the centre ray hits
  EXPECT_EQ(f.trace[0], 0.0f);             // the corner misses
}

TEST(Render, ThreadsPassSizeAndChunkDoNotChangeOneBit) {
  const Program p = screen_program();
  Renderer renderer(p, SceneSettings{});
  RenderRequest r = small_request();
  r.threads = 1;
  const Frame base = renderer.render(r);
  for (int threads : {1, 2})
    for (int rows : {1, 4, 0})
      for (size_t chunk : {size_t(0), size_t(7), size_t(64)}) {
        RenderRequest q = r;
        q.threads = threads, q.rows_per_pass = rows, q.chunk = chunk;
        SCOPED_TRACE(testing::Message() << "threads " << threads << " rows " << rows << " chunk " << chunk);
        expect_frames_identical(base, renderer.render(q));
      }
}

// render_into does not clear a reused frame: every plane must still be written in full,
// whatever the frame held before (poisoned with NaN here, then other sizes and modes).
TEST(Render, RenderIntoAReusedFrameEqualsAFreshRender) {
  const Program p = screen_program();
  Renderer renderer(p, SceneSettings{});
  RenderRequest r = small_request();
  const Frame fresh = renderer.render(r);
  Frame reused;
  reused.color.assign(fresh.color.size() + 50, std::nanf(""));
  reused.aux.assign(fresh.aux.size(), std::nanf(""));
  reused.trace.assign(fresh.trace.size() * 2, std::nanf(""));
  reused.jitter.assign(fresh.jitter.size(), std::nanf(""));
  renderer.render_into(r, reused);
  expect_frames_identical(fresh, reused);

  RenderRequest other = r;  // another size, no trace, no jitter, several samples
  other.width = 7, other.height = 4, other.trace = false, other.jitter_channels = false, other.spp = 3;
  renderer.render_into(other, reused);
  expect_frames_identical(renderer.render(other), reused);
  renderer.render_into(r, reused);  // and back
  expect_frames_identical(fresh, reused);
}

// Trace planes written where the request says, transformed as they are stored: the same
// values as the frame's trace whitened afterwards, in any pass size; the rest of the frame is
// unchanged and its trace stays empty.
TEST(Render, TraceDestinationsGetTheWhitenedTraceInEveryPassSize) {
  const Program p = screen_program();
  Renderer renderer(p, SceneSettings{});
  const RenderRequest r = small_request();
  const Frame base = renderer.render(r);
  const size_t n = size_t(r.width) * r.height, channels = p.trace.size();
  ASSERT_GT(channels, 1u);
  WhiteningStats stats;
  for (size_t c = 0; c < channels; ++c) {
    ChannelWhitening w;
    w.scale = 0.5f + float(c);
    w.bias = -0.25f * float(c);
    stats.channels.push_back(w);
  }
  for (int rows : {1, 3, 0}) {
    RenderRequest q = r;
    q.rows_per_pass = rows;
    std::vector<float> planes(channels * n, -7.0f);
    for (size_t c = 0; c < channels; ++c) {
      q.trace_destinations.push_back(c == 1 ? nullptr : planes.data() + c * n);  // channel 1 not wanted
      q.trace_transforms.push_back(whitening_transform(stats, c));
    }
    const Frame f = renderer.render(q);
    EXPECT_TRUE(f.trace.empty());
    EXPECT_EQ(f.color, base.color);
    EXPECT_EQ(f.jitter, base.jitter);
    for (size_t c = 0; c < channels; ++c)
      for (size_t i = 0; i < n; ++i)
        ASSERT_EQ(planes[c * n + i], c == 1 ? -7.0f : stats.apply(c, base.trace[c * n + i]))
            << "channel " << c << " pixel " << i << " rows " << rows;
  }
  RenderRequest bad = r;
  bad.trace_destinations.assign(channels + 1, nullptr);
  EXPECT_THROW(renderer.render(bad), std::invalid_argument);
  bad = r;
  bad.trace_transforms.assign(channels - 1, PlaneTransform{});
  EXPECT_THROW(renderer.render(bad), std::invalid_argument);
}

// A loop with an early exit is mostly skippable work, so renders without trace lay lanes
// out in 16x16 tiles (render.cpp); windows that are no multiple of the tile, any pass
// size, chunk and thread count, and several samples must still give the same bits, equal
// to the interpreter's.
TEST(Render, TiledLaneOrderOfALoopShaderChangesNoBit) {
  const char* source = R"(
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 c = (fragCoord - vec2(20.0, 15.0)) / 9.0;
  vec2 z = vec2(0.0);
  float n = 0.0;
  for (int i = 0; i < 48; i++) {
    z = vec2(z.x * z.x - z.y * z.y, 2.0 * z.x * z.y) + c;
    if (dot(z, z) > 4.0) break;
    n += 1.0;
  }
  fragColor = vec4(n / 48.0, z.x, z.y, 1.0);
}
)";
  CompileResult compiled = compile_source(source, "loop.glsl");
  ASSERT_TRUE(compiled.ok()) << compiled.format_diagnostics();
  const Program& p = *compiled.program;
  ASSERT_GE(Executor(p).skippable_share(), 0.25) << "the test would not exercise the tiled order";
  Renderer renderer(p, SceneSettings{});
  RenderRequest r;
  r.image_width = 40, r.image_height = 30;
  r.x0 = -3, r.y0 = -2, r.width = 45, r.height = 35;  // a margin; 45 x 35: partial tiles
  r.seed = 3;
  r.trace = false;
  r.threads = 1;
  const Frame base = renderer.render(r);
  Program outputs_only = p;  // the frame has no trace planes to compare
  outputs_only.trace.clear();
  expect_matches_interpreter(outputs_only, SceneSettings{}, r, base);
  for (int threads : {1, 2})
    for (int rows : {0, 5, 16, 35})
      for (size_t chunk : {size_t(0), size_t(7), size_t(100)}) {
        RenderRequest q = r;
        q.threads = threads, q.rows_per_pass = rows, q.chunk = chunk;
        SCOPED_TRACE(testing::Message() << "threads " << threads << " rows " << rows << " chunk " << chunk);
        expect_frames_identical(base, renderer.render(q));
      }
  RenderRequest multi = r;  // the streaming mean goes through the tiled order too
  multi.spp = 3;
  multi.jitter_channels = false;
  const Frame mean = renderer.render(multi);
  multi.rows_per_pass = 7;
  multi.threads = 2;
  expect_frames_identical(mean, renderer.render(multi));
}

// A w x h frame at pixel centres without trace, on one thread (the loop tests below).
RenderRequest centred_request(int w, int h) {
  RenderRequest r;
  r.image_width = w, r.image_height = h;
  r.x0 = 0, r.y0 = 0, r.width = w, r.height = h;
  r.sigma = 0;
  r.trace = false;
  r.threads = 1;
  return r;
}

// A loop-carried bool that is itself a guard: found' = select(c, true, found) is computed
// in place, and a chunk where c is false everywhere used to skip it and leave its flag as
// the previous chunk had it, so `if (found)` work was skipped where found was true.
TEST(Render, AGuardComputedByAnInPlaceSelectIsNeverSkipped) {
  const char* source = R"(
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  bool found = false;
  float acc = 0.0;
  for (int i = 0; i < 12; i++) {
    if (fragCoord.x > float(i) * 4.0) found = true;
    if (found) acc += sin(float(i) + fragCoord.y);
  }
  fragColor = vec4(acc, 0.0, 0.0, 1.0);
}
)";
  CompileResult compiled = compile_source(source, "found.glsl");
  ASSERT_TRUE(compiled.ok()) << compiled.format_diagnostics();
  Program p = *compiled.program;
  p.trace.clear();
  Renderer renderer(p, SceneSettings{});
  const RenderRequest r = centred_request(48, 8);
  for (size_t chunk : {size_t(8), size_t(16), size_t(0)}) {
    RenderRequest q = r;
    q.chunk = chunk;
    q.rows_per_pass = 1;
    const Frame f = renderer.render(q);
    expect_matches_interpreter(p, SceneSettings{}, q, f);
  }
}

// Random loop shaders: loop-carried floats and bools that guard later work, breaks,
// continues and ternaries, with conditions on fragCoord and on the carried values, so
// that within a chunk lanes leave and enter guarded regions at different iterations.
// Each against the interpreter at several chunk sizes and pass heights (chunks with a
// guard false on every lane, true on every lane, and mixed), the pattern behind the
// stale-flag bug above.
std::string random_loop_shader(uint32_t seed) {
  uint32_t state = seed * 2654435761u + 12345u;
  auto next = [&](uint32_t n) {
    state = state * 1664525u + 1013904223u;
    return (state >> 8) % n;
  };
  auto fvar = [&] { return "a" + std::to_string(next(3)); };
  auto bvar = [&] { return "b" + std::to_string(next(2)); };
  auto constant = [&] { return std::to_string(int(next(40)) - 10) + ".25"; };
  auto condition = [&]() -> std::string {
    switch (next(5)) {
      case 0: return "fragCoord.x > " + constant() + " + float(i) * 2.0";
      case 1: return "fragCoord.y < " + constant() + " - float(i)";
      case 2: return fvar() + " > " + constant();
      case 3: return "sin(" + fvar() + " + float(i)) > 0.3";
      default: return bvar() + " && " + fvar() + " < " + constant();
    }
  };
  auto value = [&]() -> std::string {
    switch (next(4)) {
      case 0: return "sin(" + fvar() + " * 0.7 + float(i))";
      case 1: return fvar() + " * 0.5 + " + constant();
      case 2: return "sqrt(abs(" + fvar() + ")) - fragCoord.y * 0.1";
      default: return "floor(fragCoord.x * 0.3) - " + fvar();
    }
  };
  std::string body;
  const uint32_t statements = 2 + next(5);
  for (uint32_t k = 0; k < statements; ++k) {
    switch (next(7)) {
      case 0: body += "    if (" + condition() + ") " + bvar() + " = true;\n"; break;
      case 1: body += "    if (" + bvar() + ") " + fvar() + " += " + value() + ";\n"; break;
      case 2: body += "    if (" + condition() + ") break;\n"; break;
      case 3: body += "    if (" + condition() + ") continue;\n"; break;
      case 4: body += "    " + fvar() + " = " + condition() + " ? " + value() + " : " + fvar() + ";\n"; break;
      case 5: body += "    " + bvar() + " = " + bvar() + " || " + condition() + ";\n"; break;
      default: body += "    if (" + bvar() + " && " + condition() + ") { " + fvar() + " = " + value() + "; }\n"; break;
    }
  }
  return "void mainImage(out vec4 fragColor, in vec2 fragCoord) {\n"
         "  float a0 = fragCoord.x * 0.1, a1 = fragCoord.y * 0.2, a2 = 0.0;\n"
         "  bool b0 = false, b1 = fragCoord.x > 20.0;\n"
         "  for (int i = 0; i < " + std::to_string(3 + next(10)) + "; i++) {\n" + body +
         "  }\n"
         "  fragColor = vec4(a0, a1, a2 + (b0 ? 1.0 : 0.0), b1 ? 1.0 : 0.5);\n"
         "}\n";
}

TEST(Render, RandomLoopShadersAgreeWithTheInterpreterAtAnyChunking) {
  size_t programs = 0, skippable = 0;
  const SceneGeometry no_geometry{GeometrySettings{}};
  for (uint32_t seed = 0; seed < 60; ++seed) {
    const std::string source = random_loop_shader(seed);
    CompileResult compiled = compile_source(source, "random_loop.glsl");
    ASSERT_TRUE(compiled.ok()) << compiled.format_diagnostics() << "\n" << source;
    Program p = *compiled.program;
    p.trace.clear();
    skippable += Executor(p).skippable_share() > 0;
    Renderer renderer(p, SceneSettings{});
    RenderRequest r = centred_request(40, 24);
    r.jitter_channels = false;
    for (size_t chunk : {size_t(8), size_t(16), size_t(0)})
      for (int rows : {1, 0}) {
        RenderRequest q = r;
        q.chunk = chunk, q.rows_per_pass = rows;
        const Frame f = renderer.render(q);
        const size_t n = size_t(f.width) * f.height;
        size_t wrong = 0;
        std::string first;
        for (int y = 0; y < f.height; ++y)
          for (int x = 0; x < f.width; ++x) {
            const auto vals = interpret(p.graph, documented_inputs(p, SceneSettings{}, no_geometry, q, x, y, 0, nullptr));
            for (size_t c = 0; c < 3; ++c) {
              const float want = as_float(p, p.outputs[0].components[c], vals), got = f.color[c * n + size_t(y) * f.width + x];
              if (std::memcmp(&want, &got, 4) != 0 && !(want != want && got != got)) {
                if (wrong++ == 0)
                  first = "pixel (" + std::to_string(x) + ", " + std::to_string(y) + ") channel " + std::to_string(c) +
                          ": " + std::to_string(got) + ", interpreter " + std::to_string(want);
              }
            }
          }
        ASSERT_EQ(wrong, 0u) << "seed " << seed << " chunk " << chunk << " rows " << rows << ": " << first << "\n" << source;
      }
    ++programs;
  }
  EXPECT_EQ(programs, 60u);
  EXPECT_GT(skippable, 30u);  // most programs have guarded work the executor may skip
}

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

TEST(Render, SameSeedSameExrBytesForAnyThreadCount) {
  const Program p = screen_program();
  Renderer renderer(p, SceneSettings{});
  const fs::path dir = fs::temp_directory_path() / ("shadetrace_render_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  RenderRequest r = small_request();
  const auto manifest = trace_manifest(p);
  r.threads = 1;
  write_exr((dir / "a.exr").string(), renderer.render(r), manifest, false);
  r.threads = 2;
  r.rows_per_pass = 2;
  write_exr((dir / "b.exr").string(), renderer.render(r), manifest, false);
  r.seed = 8;
  write_exr((dir / "c.exr").string(), renderer.render(r), manifest, false);
  const std::string a = file_bytes((dir / "a.exr").string());
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(a, file_bytes((dir / "b.exr").string()));
  EXPECT_NE(a, file_bytes((dir / "c.exr").string()));
  fs::remove_all(dir);
}

TEST(Render, MarginWindowEvaluatesOutsideTheImageAndKeepsInteriorPixels) {
  const Program p = screen_program();
  Renderer renderer(p, SceneSettings{});
  RenderRequest full = small_request();
  full.x0 = 0, full.y0 = 0, full.width = 40, full.height = 30;
  const Frame inner = renderer.render(full);
  RenderRequest margin = full;
  margin.x0 = -4, margin.y0 = -4, margin.width = 48, margin.height = 38;
  const Frame outer = renderer.render(margin);
  expect_matches_interpreter(p, SceneSettings{}, margin, outer);
  const size_t n_in = 40 * 30, n_out = 48 * 38;
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x) {
      const size_t i = size_t(y) * 40 + x, o = size_t(y + 4) * 48 + (x + 4);
      for (size_t c = 0; c < 3; ++c) ASSERT_EQ(inner.color[c * n_in + i], outer.color[c * n_out + o]);
      for (size_t t = 0; t < p.trace.size(); ++t) ASSERT_EQ(inner.trace[t * n_in + i], outer.trace[t * n_out + o]);
    }
  EXPECT_LT(outer.color[0], 0.0f);  // fragCoord.x < 0 left of the image
}

TEST(Render, MultiSampleIsTheStreamingMeanOfIndependentSamples) {
  const Program p = screen_program();
  Renderer renderer(p, SceneSettings{});
  RenderRequest r = small_request();
  r.trace = false;
  r.spp = 16;
  r.sigma = 0.5f;
  const Frame f = renderer.render(r);
  EXPECT_TRUE(f.trace.empty());
  EXPECT_TRUE(f.jitter.empty());
  const size_t n = size_t(r.width) * r.height;
  const SceneGeometry none(GeometrySettings{});
  for (int wy = 0; wy < r.height; wy += 4)
    for (int wx = 0; wx < r.width; wx += 3) {
      double sum[3] = {0, 0, 0}, depth = 0;
      for (int k = 0; k < r.spp; ++k) {
        const auto vals = interpret(p.graph, documented_inputs(p, SceneSettings{}, none, r, r.x0 + wx, r.y0 + wy, uint32_t(k)));
        for (int c = 0; c < 3; ++c) sum[c] += as_float(p, p.outputs[0].components[size_t(c)], vals);
        depth += as_float(p, p.outputs[1].components[0], vals);
      }
      const size_t i = size_t(wy) * r.width + wx;
      for (size_t c = 0; c < 3; ++c) EXPECT_EQ(f.color[c * n + i], float(sum[c] / r.spp));
      EXPECT_EQ(f.aux[i], float(depth / r.spp));
    }
  // Memory does not grow with the sample count.
  RenderRequest many = r;
  many.spp = 1000;
  EXPECT_EQ(renderer.estimated_frame_bytes(many), renderer.estimated_frame_bytes(r));
}

TEST(Render, MalformedRequestsAreRejected) {
  const Program p = screen_program();
  Renderer renderer(p, SceneSettings{});
  RenderRequest r = small_request();
  r.spp = 4;  // trace requested with spp > 1
  EXPECT_THROW(renderer.render(r), std::invalid_argument);
  r = small_request();
  r.width = 0;
  EXPECT_THROW(renderer.render(r), std::invalid_argument);
  r = small_request();
  r.sigma = NAN;
  EXPECT_THROW(renderer.render(r), std::invalid_argument);
}

TEST(Render, UnknownInputsAndUnboundTexturesAreConstructionErrors) {
  ProgramMaker m;
  const NodeId q = m.input("rayDirection", 0, InputKind::PerPixel);
  m.output("fragColor", {q, q, q});
  EXPECT_THROW(Renderer(m.p, SceneSettings{}), std::runtime_error);

  ProgramMaker t;
  const NodeId u = t.f(0.5f);
  const NodeId s = t.b.make(Op::Texture, Type::F32, {u, u, t.f(0.0f)}, 0);
  t.output("fragColor", {s, s, s});
  t.p.textures_used = {0};
  EXPECT_THROW(Renderer(t.p, SceneSettings{}), std::runtime_error);
  SceneSettings missing;
  missing.textures[0] = "/no/such/texture.png";
  EXPECT_THROW(Renderer(t.p, missing), std::runtime_error);
}

TEST(Render, TexturesAreSampledThroughTheSceneSettings) {
  const std::string path = (fs::temp_directory_path() / "shadetrace_render_texture.png").string();
  {
    std::vector<unsigned char> px(8 * 4 * 3);
    for (size_t i = 0; i < px.size(); ++i) px[i] = static_cast<unsigned char>(i * 37 % 251);
    auto out = OIIO::ImageOutput::create(path);
    ASSERT_TRUE(out);
    ASSERT_TRUE(out->open(path, OIIO::ImageSpec(8, 4, 3, OIIO::TypeDesc::UINT8)));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, px.data()));
    out->close();
  }
  ProgramMaker m;
  const NodeId fx = m.input("fragCoord", 0, InputKind::FragCoord), fy = m.input("fragCoord", 1, InputKind::FragCoord);
  const NodeId cw = m.input("iChannelResolution[0]", 0, InputKind::Uniform);
  const NodeId u = m.op(Op::Div, {fx, m.f(17.0f)}), v = m.op(Op::Div, {fy, m.f(13.0f)});
  const NodeId lod = m.f(0.5f);
  const NodeId r = m.b.make(Op::Texture, Type::F32, {u, v, lod}, 0);
  const NodeId g = m.b.make(Op::Texture, Type::F32, {u, v, lod}, 1);
  m.output("fragColor", {r, g, cw});
  m.p.textures_used = {0};
  SceneSettings scene;
  scene.textures[0] = path;
  Renderer renderer(m.p, scene);
  const RenderRequest req = small_request();
  const Frame f = renderer.render(req);
  const ImageTextureSampler reference(scene.textures);
  fs::remove(path);
  expect_matches_interpreter(m.p, scene, req, f, &reference);
  EXPECT_EQ(f.color[2 * 13 * 9], 8.0f);  // iChannelResolution[0].x
}

}  // namespace
}  // namespace st
