// compiler/validate.h: every shader we have is a valid program after lowering and after
// every trace pass, and a broken program is reported with what is wrong.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "compiler/compile.h"
#include "compiler/passes/pipeline.h"
#include "compiler/validate.h"

namespace st {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> every_shader() {
  std::vector<fs::path> files;
  for (const char* dir : {"shaders", "shaders/conformance", "tests/compiler/golden"})
    for (const auto& e : fs::directory_iterator(fs::path(SHADETRACE_SOURCE_DIR) / dir))
      if (e.path().extension() == ".glsl") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

std::string joined(const std::vector<std::string>& problems) {
  std::string s;
  for (const std::string& p : problems) s += p + "\n";
  return s;
}

TEST(Validate, EveryShaderIsValidAfterLoweringAndAfterEveryTracePass) {
  const std::vector<fs::path> shaders = every_shader();
  ASSERT_GT(shaders.size(), 20u);
  for (const fs::path& f : shaders) {
    SCOPED_TRACE(f.string());
    CompileResult r = compile_file(f.string());
    ASSERT_TRUE(r.ok()) << r.format_diagnostics();
    EXPECT_EQ(joined(validate(*r.program)), "");
    for (const char* strategy : {"uniform", "full", "mean_var", "loop:2"}) {
      Program p = *r.program;
      TracePipelineOptions options;
      options.strategy = strategy;
      options.emulate_branches = true;  // appends selects: checked too
      options.validate_each_pass = true;
      EXPECT_NO_THROW(run_trace_passes(p, options)) << strategy;
    }
  }
}

// A small valid program: fragColor = (x + 1, x, x, x) with x an input, traced.
Program small_program() {
  Program p;
  p.inputs.push_back({"x", 0, InputKind::PerPixel, Type::F32});
  GraphBuilder b(p.graph);
  const NodeId x = b.input(0, Type::F32);
  const NodeId y = b.make(Op::Add, Type::F32, {x, b.constant_f32(1.0f)});
  p.outputs.push_back({"fragColor", {y, x, x, x}, {}});
  p.trace = {x, y};
  return p;
}

TEST(Validate, BrokenProgramsAreReportedWithTheirFault) {
  EXPECT_EQ(joined(validate(small_program())), "");
  auto first_problem = [](const Program& p) {
    const std::vector<std::string> problems = validate(p);
    return problems.empty() ? std::string("(valid)") : problems.front();
  };
  {
    Program p = small_program();
    p.graph.nodes[2].args[1] = 2;  // the Add reads itself
    EXPECT_NE(first_problem(p).find("not an earlier one"), std::string::npos) << first_problem(p);
  }
  {
    Program p = small_program();
    p.graph.nodes[2].type = Type::I32;  // an int Add of floats
    EXPECT_NE(first_problem(p).find("arithmetic needs number operands"), std::string::npos) << first_problem(p);
  }
  {
    Program p = small_program();
    p.trace.push_back(NodeId(p.graph.size()));
    EXPECT_NE(first_problem(p).find("trace channel node 3 out of range"), std::string::npos) << first_problem(p);
  }
  {
    Program p = small_program();
    p.inputs[0].type = Type::I32;
    EXPECT_NE(first_problem(p).find("input slot"), std::string::npos) << first_problem(p);
  }
  {
    Program p = small_program();
    p.outputs[0].components.pop_back();
    EXPECT_NE(first_problem(p).find("fragColor"), std::string::npos) << first_problem(p);
  }
  {
    Program p = small_program();
    GraphBuilder b(p.graph);
    const NodeId t = b.make(Op::Texture, Type::F32, {0, 0, 0}, 2 * 4);  // iChannel2, not recorded as read
    p.trace.push_back(t);
    EXPECT_NE(first_problem(p).find("textures_used"), std::string::npos) << first_problem(p);
  }
}

}  // namespace
}  // namespace st
