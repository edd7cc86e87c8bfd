// The experiments behind docs/MESA_FP.md, rerun: each probe in tests/compiler/data/mesa_fp/
// computes four float expressions of per-pixel operands (an integer hash of the pixel, exact
// everywhere) and Mesa llvmpipe renders it at a 32x32 grid of pixel centres. Under
// FpMode::Mesa our reference interpreter must give llvmpipe's bits on every pixel and channel;
// where the probe's header says strict evaluation differs, strict must differ somewhere (the
// rule is real, on this Mesa), and where it says not, strict must match too.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "compiler/compile.h"
#include "compiler/interpreter.h"
#include "tests/tools/conformance_suite.h"
#include "tests/tools/mesa_oracle.h"

namespace st {
namespace {

namespace fs = std::filesystem;
using tools::MesaResult;
using tools::MesaSampling;

MesaSampling probe_grid() {
  MesaSampling s;  // 32x32 samples over 960x640, every 30th column and 20th row
  s.time = tools::kConformanceTime;
  return s;
}

std::vector<std::string> probes() {
  std::vector<std::string> paths;
  for (const auto& e : fs::directory_iterator(fs::path(SHADETRACE_SOURCE_DIR) / "tests/compiler/data/mesa_fp"))
    if (e.path().extension() == ".glsl") paths.push_back(e.path().string());
  std::sort(paths.begin(), paths.end());
  return paths;
}

bool strict_differs(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line))
    if (line.find("Strict differs from llvmpipe: yes") != std::string::npos) return true;
  return false;
}

// Pixels (of 32x32) whose four fragColor channels all equal Mesa's bits.
int exact_pixels(const std::string& path, FpMode mode, const MesaSampling& s, const std::vector<float>& mesa) {
  CompileOptions options;
  options.fp_mode = mode;
  CompileResult r = compile_file(path, options);
  EXPECT_TRUE(r.ok()) << r.format_diagnostics();
  if (!r.ok()) return -1;
  const Program& p = *r.program;
  int exact = 0;
  for (int j = 0; j < s.rows; ++j)
    for (int i = 0; i < s.columns; ++i) {
      const auto fc = s.frag_coord(i, j);
      std::vector<Value> inputs;
      for (const InputSlot& slot : p.inputs)
        inputs.push_back(slot.kind == InputKind::FragCoord ? Value::f(fc[size_t(slot.component)])
                         : slot.name == "iFrame"          ? Value::i(0)
                                                          : Value::f(0.0f));
      const std::vector<Value> values = interpret(p.graph, inputs);
      bool all = true;
      for (int c = 0; c < 4; ++c)
        all = all && values[p.outputs[0].components[size_t(c)]].bits ==
                         std::bit_cast<uint32_t>(mesa[(size_t(j) * size_t(s.columns) + size_t(i)) * 4 + size_t(c)]);
      exact += all;
    }
  return exact;
}

class MesaFpProbe : public testing::TestWithParam<std::string> {};

TEST_P(MesaFpProbe, MesaModeGivesLlvmpipesBits) {
  const std::string probe = GetParam();
  const MesaSampling s = probe_grid();
  const MesaResult llvmpipe = tools::run_mesa_render(tools::mesa_render_binary(), probe, "llvmpipe", s);
  if (llvmpipe.status == MesaResult::Status::NoContext) GTEST_SKIP() << llvmpipe.log;
  ASSERT_EQ(llvmpipe.status, MesaResult::Status::Ok) << llvmpipe.log;
  const int all = s.columns * s.rows;
  EXPECT_EQ(exact_pixels(probe, FpMode::Mesa, s, llvmpipe.rgba), all) << probe;
  const int strict = exact_pixels(probe, FpMode::Strict, s, llvmpipe.rgba);
  if (strict_differs(probe))
    EXPECT_LT(strict, all) << probe << ": strict evaluation matches llvmpipe, so the probe shows no rule";
  else
    EXPECT_EQ(strict, all) << probe;
}

std::string probe_name(const testing::TestParamInfo<std::string>& info) { return fs::path(info.param).stem().string(); }

INSTANTIATE_TEST_SUITE_P(Probes, MesaFpProbe, testing::ValuesIn(probes()), probe_name);

}  // namespace
}  // namespace st
