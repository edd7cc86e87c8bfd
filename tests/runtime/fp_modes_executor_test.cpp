// Interpreter, constant folding and executor agree bit for bit in both floating-point modes
// (compiler/fp_mode.h): each Mesa probe of tests/compiler/data/mesa_fp/ whose graph holds no
// approximated function (runtime/vmath.h) is compiled strict and mesa, run through the trace
// passes, rendered by the Renderer with its trace, and every colour value and every trace
// channel compared with the reference interpreter at the same pixel centre.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <filesystem>
#include <string>
#include <vector>

#include "compiler/compile.h"
#include "compiler/interpreter.h"
#include "compiler/passes/pipeline.h"
#include "runtime/render.h"

namespace st {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> probes() {
  std::vector<std::string> paths;
  for (const auto& e : fs::directory_iterator(fs::path(SHADETRACE_SOURCE_DIR) / "tests/compiler/data/mesa_fp"))
    if (e.path().extension() == ".glsl") paths.push_back(e.path().string());
  std::sort(paths.begin(), paths.end());
  return paths;
}

bool approximated(Op op) {
  switch (op) {
    case Op::Sqrt: case Op::InverseSqrt: case Op::Exp: case Op::Exp2: case Op::Log: case Op::Log2: case Op::Pow:
    case Op::Sin: case Op::Cos: case Op::Tan: case Op::Asin: case Op::Acos: case Op::Atan: case Op::Atan2:
    case Op::Sinh: case Op::Cosh: case Op::Tanh: case Op::Asinh: case Op::Acosh: case Op::Atanh:
      return true;
    default: return false;
  }
}

float as_plane_value(const Value& v, Type t) {
  switch (t) {
    case Type::F32: return v.as_f();
    case Type::I32: return float(v.as_i());
    case Type::U32: return float(v.as_u());
    case Type::Bool: return v.as_b() ? 1.0f : 0.0f;
  }
  return 0.0f;
}

class FpModesExecutor : public testing::TestWithParam<std::string> {};

TEST_P(FpModesExecutor, ExecutorMatchesInterpreterBitForBit) {
  for (FpMode mode : {FpMode::Strict, FpMode::Mesa}) {
    SCOPED_TRACE(std::string(fp_mode_name(mode)));
    CompileOptions options;
    options.fp_mode = mode;
    CompileResult r = compile_file(GetParam(), options);
    ASSERT_TRUE(r.ok()) << r.format_diagnostics();
    Program& p = *r.program;
    run_trace_passes(p);
    if (std::any_of(p.graph.nodes.begin(), p.graph.nodes.end(), [](const Node& n) { return approximated(n.op); }))
      GTEST_SKIP() << "approximated functions: the executor's own error bounds apply (runtime/vmath.h)";
    Renderer renderer(p, SceneSettings{});
    RenderRequest request;
    request.x0 = 101, request.y0 = 203, request.width = 24, request.height = 10;
    request.sigma = 0.0f;
    request.jitter_channels = false;
    const Frame frame = renderer.render(request);
    const size_t pixels = size_t(frame.width) * size_t(frame.height);
    ASSERT_EQ(frame.trace.size(), p.trace.size() * pixels);
    int mismatches = 0;
    for (int y = 0; y < frame.height; ++y)
      for (int x = 0; x < frame.width; ++x) {
        const float fx = float(request.x0 + x) + 0.5f, fy = float(request.image_height - (request.y0 + y)) - 0.5f;
        std::vector<Value> inputs;
        for (const InputSlot& s : p.inputs)
          inputs.push_back(s.kind == InputKind::FragCoord ? Value::f(s.component == 0 ? fx : fy)
                           : s.type == Type::I32         ? Value::i(0)
                                                         : Value::f(0.0f));
        const std::vector<Value> values = interpret(p.graph, inputs);
        const size_t at = size_t(y) * size_t(frame.width) + size_t(x);
        for (size_t c = 0; c < 3; ++c)
          mismatches += std::bit_cast<uint32_t>(frame.plane(frame.color, c)[at]) !=
                        values[p.outputs[0].components[c]].bits;
        for (size_t t = 0; t < p.trace.size(); ++t) {
          const NodeId id = p.trace[t];
          mismatches += std::bit_cast<uint32_t>(frame.plane(frame.trace, t)[at]) !=
                        std::bit_cast<uint32_t>(as_plane_value(values[id], p.graph[id].type));
        }
      }
    EXPECT_EQ(mismatches, 0) << GetParam();
  }
}

std::string probe_name(const testing::TestParamInfo<std::string>& info) { return fs::path(info.param).stem().string(); }

INSTANTIATE_TEST_SUITE_P(Probes, FpModesExecutor, testing::ValuesIn(probes()), probe_name);

}  // namespace
}  // namespace st
