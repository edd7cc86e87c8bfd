// The renderer's own per-sample cost, apart from the shader: jitter generation (per pixel
// and by rows) and a whole 960x640 1-spp render of a program that only copies its inputs
// to the outputs (so the executor does almost nothing), per geometry kind.
// Prints the median of 7 runs, in wall-clock and process-CPU milliseconds.
//
// usage: bench_render_inputs [--threads T]   (default 1: per-core cost)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <functional>
#include <string>
#include <vector>

#include "compiler/ir.h"
#include "runtime/render.h"
#include "runtime/rng.h"

namespace {

constexpr int kWidth = 960, kHeight = 640, kRuns = 7;

struct Timing {
  double wall_ms, cpu_ms;
};

Timing median_timing(const std::function<void()>& work) {
  work();  // warm-up
  std::vector<double> wall, cpu;
  for (int i = 0; i < kRuns; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    work();
    cpu.push_back(1000.0 * double(std::clock() - c0) / CLOCKS_PER_SEC);
    wall.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(wall.begin(), wall.end());
  std::sort(cpu.begin(), cpu.end());
  return {wall[kRuns / 2], cpu[kRuns / 2]};
}

// fragColor = (fragCoord.x, rayDir.x + hitUV.x, hitDistance): every input kind is filled.
st::Program copy_inputs_program(bool with_hits) {
  st::Program p;
  st::GraphBuilder b(p.graph);
  auto input = [&](const char* name, int c, st::InputKind kind) {
    p.inputs.push_back({name, c, kind, st::Type::F32});
    return b.input(uint32_t(p.inputs.size() - 1), st::Type::F32);
  };
  const st::NodeId fx = input("fragCoord", 0, st::InputKind::FragCoord);
  const st::NodeId dx = input("rayDir", 0, st::InputKind::PerPixel);
  if (!with_hits) {
    p.outputs.push_back({"fragColor", {fx, dx, fx}, {}});
    return p;
  }
  const st::NodeId u = input("hitUV", 0, st::InputKind::PerPixel);
  const st::NodeId t = input("hitDistance", 0, st::InputKind::PerPixel);
  p.outputs.push_back({"fragColor", {fx, b.make(st::Op::Add, st::Type::F32, {dx, u}), t}, {}});
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 1;
  if (argc == 3 && !std::strcmp(argv[1], "--threads")) threads = std::atoi(argv[2]);
  std::printf("renderer input cost, %dx%d, 1 spp, threads %d (median of %d runs)\n", kWidth, kHeight, threads, kRuns);
  std::printf("%-40s %10s %10s %12s\n", "what", "wall ms", "CPU ms", "CPU ns/px");
  const double pixels = double(kWidth) * kHeight;
  auto row = [&](const char* what, Timing t) {
    std::printf("%-40s %10.1f %10.1f %12.1f\n", what, t.wall_ms, t.cpu_ms, 1e6 * t.cpu_ms / pixels);
  };

  float sink = 0;
  row("jitter, one sample_jitter per pixel", median_timing([&] {
        for (int y = 0; y < kHeight; ++y)
          for (int x = 0; x < kWidth; ++x) sink += st::sample_jitter(1, 0, st::pixel_index(x, y), 0).n1;
      }));
  std::vector<float> n1(kWidth), n2(kWidth);
  row("jitter, sample_jitter_row", median_timing([&] {
        for (int y = 0; y < kHeight; ++y) {
          st::sample_jitter_row(1, 0, 0, y, kWidth, 0, n1.data(), n2.data());
          sink += n1[7];
        }
      }));

  st::RenderRequest request;
  request.image_width = request.width = kWidth;
  request.image_height = request.height = kHeight;
  request.trace = false;
  request.threads = threads;
  request.camera.position = {0, 0, 10};
  request.camera.angles = {3.0f, 0.2f, 0.1f};  // looking down at the plane / sphere
  struct Case {
    const char* name;
    st::GeometryKind kind;
  };
  for (const Case& c : {Case{"render, geometry none", st::GeometryKind::None},
                        Case{"render, geometry plane (analytic)", st::GeometryKind::Plane},
                        Case{"render, geometry sphere (Embree)", st::GeometryKind::Sphere}}) {
    st::SceneSettings scene;
    scene.geometry.kind = c.kind;
    scene.geometry.sphere_radius = 4;
    const st::Renderer renderer(copy_inputs_program(c.kind != st::GeometryKind::None), scene);
    row(c.name, median_timing([&] { sink += renderer.render(request).color[5]; }));
  }
  std::printf("(checksum %g)\n", double(sink));
  return 0;
}
