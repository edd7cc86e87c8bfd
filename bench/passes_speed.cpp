// Speed of the trace passes on a synthetic 100k-node program shaped like a big shader:
// a ray-march loop (iterative), a Mandelbrot-style loop (plain), black-box calls, branches,
// affine steps and uniform-only arithmetic. Target: the whole default pipeline < 1 s.
// Prints the median of 5 runs of the default pipeline, then one run per strategy.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "compiler/ir.h"
#include "compiler/passes/pipeline.h"

namespace {

using namespace st;

Program build_program(size_t target_nodes) {
  Program p;
  p.graph.files.push_back("synthetic.glsl");
  GraphBuilder b(p.graph);
  auto input = [&](const char* name, int comp, InputKind kind) {
    p.inputs.push_back(InputSlot{name, comp, kind, Type::F32});
    return b.input(static_cast<uint32_t>(p.inputs.size() - 1), Type::F32);
  };
  const NodeId fx = input("fragCoord", 0, InputKind::FragCoord), fy = input("fragCoord", 1, InputKind::FragCoord);
  const NodeId time = input("iTime", 0, InputKind::Uniform);
  const NodeId rd = input("rayDir", 2, InputKind::PerPixel), ro = input("rayOrigin", 2, InputKind::PerPixel);
  auto f = [&](Op op, std::initializer_list<NodeId> a) { return b.make(op, Type::F32, a); };
  auto c = [&](float v) { return b.constant_f32(v); };
  uint32_t line = 1;
  const std::string names[] = {"p", "d", "t", "z", "w", "col"};
  auto at = [&](int name) { b.loc = SourceLoc{0, line++, 1}, b.name = names[name]; };
  // A black-box call: "length"-like helper of a few nodes, only its return traced.
  auto blackbox_length = [&](NodeId x, NodeId y) {
    p.blackbox_calls.push_back(BlackBoxCall{"length", b.loc, {}});
    b.blackbox = static_cast<int32_t>(p.blackbox_calls.size() - 1);
    const NodeId r = f(Op::Sqrt, {f(Op::Add, {f(Op::Mul, {x, x}), f(Op::Mul, {y, y})})});
    b.blackbox = -1;
    p.blackbox_calls.back().returns = {r};
    return r;
  };
  const NodeId wobble = f(Op::Sin, {f(Op::Mul, {time, c(0.3f)})});  // uniform-only

  std::vector<NodeId> outputs;
  // 1. Ray march: t += d, 64 iterations, body ~ 1/3 of the budget.
  {
    const int iters = 64;
    const int loop = static_cast<int>(p.loops.size());
    p.loops.push_back(LoopInfo{});
    p.loops[loop].iterations = iters;
    CarriedValue t{"t", c(0), {}, true};
    NodeId prev = t.before, active = b.constant_bool(true);
    const size_t body = target_nodes / 3 / iters;
    for (int i = 0; i < iters; ++i) {
      b.loop = LoopContext{loop, i};
      at(0);
      NodeId v = f(Op::Add, {ro, f(Op::Mul, {rd, prev})});
      for (size_t k = 0; k + 6 < body; k += 3) {
        at(1);
        v = f(Op::Add, {f(Op::Sin, {f(Op::Mul, {v, c(1.7f + static_cast<float>(k))})}), blackbox_length(v, wobble)});
      }
      const NodeId d = f(Op::Sub, {f(Op::Abs, {v}), c(1)});
      active = b.make(Op::And, Type::Bool, {active, b.make(Op::Gt, Type::Bool, {d, c(1e-3f)})});
      p.loops[loop].active.push_back(active);
      at(2);
      prev = f(Op::Select, {active, f(Op::Add, {prev, d}), prev});
      t.after.push_back(prev);
    }
    p.loops[loop].carried.push_back(t);
    b.loop = {};
    outputs.push_back(prev);
  }
  // 2. Mandelbrot-style plain loop, 100 iterations.
  {
    const int iters = 100;
    const int loop = static_cast<int>(p.loops.size());
    p.loops.push_back(LoopInfo{});
    p.loops[loop].iterations = iters;
    const NodeId cx = f(Op::Mul, {fx, c(0.003f)}), cy = f(Op::Mul, {fy, c(0.003f)});
    CarriedValue zx{"z.x", c(0), {}, true}, zy{"z.y", c(0), {}, true};
    NodeId x = zx.before, y = zy.before;
    const size_t body = target_nodes / 3 / iters;
    for (int i = 0; i < iters; ++i) {
      b.loop = LoopContext{loop, i};
      at(3);
      NodeId nx = f(Op::Add, {f(Op::Sub, {f(Op::Mul, {x, x}), f(Op::Mul, {y, y})}), cx});
      NodeId ny = f(Op::Add, {f(Op::Mul, {f(Op::Mul, {c(2), x}), y}), cy});
      for (size_t k = 0; k + 12 < body; k += 4) {  // extra work per iteration
        at(4);
        nx = f(Op::Add, {nx, f(Op::Mul, {f(Op::Cos, {ny}), c(1e-3f)})});
        ny = f(Op::Sub, {ny, f(Op::Mul, {f(Op::Sin, {nx}), c(1e-3f)})});
      }
      x = nx, y = ny;
      zx.after.push_back(x), zy.after.push_back(y);
    }
    p.loops[loop].carried = {zx, zy};
    b.loop = {};
    outputs.push_back(f(Op::Add, {x, y}));
  }
  // 3. Straight-line shading with branches (guards), affine steps and duplicates.
  {
    NodeId v = fx;
    while (p.graph.size() + 8 < target_nodes) {
      at(5);
      const NodeId cond = b.make(Op::Lt, Type::Bool, {v, fy});
      b.guard = cond;
      const NodeId then_v = f(Op::Mul, {f(Op::Sin, {v}), c(2)});
      b.guard = kNoNode;
      const NodeId else_v = f(Op::Add, {f(Op::Cos, {v}), wobble});
      v = f(Op::Add, {f(Op::Select, {cond, then_v, else_v}), f(Op::Mul, {v, c(0.5f)})});
    }
    outputs.push_back(v);
  }
  p.outputs.push_back(Output{"fragColor", {outputs[0], outputs[1], outputs[2], c(1)}, {}});
  p.builder_merged = b.merged_count();
  for (NodeId id = 0; id < p.graph.size(); ++id)
    if (p.graph[id].op != Op::Const) p.trace.push_back(id);
  return p;
}

double run_ms(const Program& base, const TracePipelineOptions& o, size_t* length) {
  Program p = base;
  const auto start = std::chrono::steady_clock::now();
  run_trace_passes(p, o);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  *length = p.trace.size();
  return ms;
}

}  // namespace

int main() {
  const Program base = build_program(100'000);
  std::printf("synthetic program: %zu nodes, %zu candidate trace channels, %zu loops, %zu black-box calls\n",
              base.graph.size(), base.trace.size(), base.loops.size(), base.blackbox_calls.size());
  std::vector<double> times;
  size_t length = 0;
  for (int i = 0; i < 5; ++i) times.push_back(run_ms(base, {}, &length));
  std::sort(times.begin(), times.end());
  std::printf("all passes, default options (uniform to 200): median %.1f ms of 5 (min %.1f, max %.1f), final length %zu"
              "  [target < 1000 ms]\n",
              times[2], times[0], times[4], length);
  for (const char* strategy : {"full", "loop", "first_last", "mean_var", "cluster"}) {
    TracePipelineOptions o;
    o.strategy = strategy;
    const double ms = run_ms(base, o, &length);
    std::printf("  strategy %-10s %9.1f ms (one run), final length %zu\n", strategy, ms, length);
  }
  TracePipelineOptions o;
  o.emulate_branches = true;
  const double ms = run_ms(base, o, &length);
  std::printf("  uniform + branch emulation %.1f ms (one run), final length %zu\n", ms, length);
  return 0;
}
