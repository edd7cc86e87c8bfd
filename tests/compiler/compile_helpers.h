// Shared helpers for the compiler tests: compile a snippet, evaluate it with the reference
// interpreter at one pixel.
#pragma once

#include <gtest/gtest.h>

#include <map>
#include <string>
#include <vector>

#include "compiler/compile.h"
#include "compiler/interpreter.h"

namespace st::test {

// Wraps a body into mainImage when the source has no entry point of its own.
inline std::string shader(const std::string& body) {
  return "void mainImage(out vec4 fragColor, in vec2 fragCoord) {\n" + body + "\n}\n";
}

inline Program compile_ok(const std::string& src, const CompileOptions& options = {}) {
  CompileResult r = compile_source(src, "test.glsl", options);
  EXPECT_TRUE(r.ok()) << r.format_diagnostics() << "\nsource:\n" << src;
  if (!r.ok()) return Program{};
  return std::move(*r.program);
}

inline std::string diagnostics_of(const std::string& src, const CompileOptions& options = {}) {
  CompileResult r = compile_source(src, "test.glsl", options);
  EXPECT_FALSE(r.ok()) << "expected an error for:\n" << src;
  return r.format_diagnostics();
}

// Values for inputs by name ("iTime", "fragCoord", ...), component-wise; missing ones are 0.
using InputValues = std::map<std::string, std::vector<float>>;

inline std::vector<Value> input_vector(const Program& p, const InputValues& values) {
  std::vector<Value> in(p.inputs.size());
  for (size_t i = 0; i < p.inputs.size(); ++i) {
    const InputSlot& s = p.inputs[i];
    auto it = values.find(s.name);
    float v = it != values.end() && size_t(s.component) < it->second.size() ? it->second[size_t(s.component)] : 0.0f;
    in[i] = s.type == Type::F32 ? Value::f(v) : s.type == Type::I32 ? Value::i(int32_t(v)) : Value::u(uint32_t(v));
  }
  return in;
}

// The named output's components at one pixel.
inline std::vector<float> run_output(const Program& p, const InputValues& values, const std::string& output = "fragColor") {
  std::vector<Value> vals = interpret(p.graph, input_vector(p, values));
  const Output* o = p.find_output(output);
  EXPECT_NE(o, nullptr) << "no output " << output;
  std::vector<float> r;
  if (o)
    for (NodeId c : o->components) r.push_back(vals[c].as_f());
  return r;
}

// Compiles `body` inside mainImage and returns fragColor at the pixel (the body writes it).
inline std::vector<float> eval_color(const std::string& body, const InputValues& values = {}) {
  Program p = compile_ok(shader(body));
  if (p.outputs.empty()) return {};
  return run_output(p, values);
}

inline void expect_near_vec(const std::vector<float>& got, const std::vector<float>& want, float tol = 1e-6f) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(got[i], want[i], tol) << "component " << i;
}

}  // namespace st::test
