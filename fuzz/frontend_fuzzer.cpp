// The preprocessor and the front end (lexer, parser, semantic checks, lowering, DCE) on
// arbitrary bytes. compile_source documents no exception: every input must end in
// diagnostics or a program, and the result must be coherent (the checks mirror
// tests/compiler/robustness_test.cpp).
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "compiler/compile.h"
#include "fuzz/fuzz_input.h"

namespace {

void require(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "frontend_fuzzer: incoherent result: %s\n", what);
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view source(reinterpret_cast<const char*>(data), size);
  try {
    const st::CompileResult r = st::compile_source(source, "fuzz.glsl");
    bool has_error = false;
    for (const st::Diagnostic& d : r.diagnostics) has_error |= d.severity == st::Diagnostic::Severity::Error;
    require(r.program.has_value() == !has_error, "a program exactly when there is no error");
    if (!r.program) {
      require(!r.format_diagnostics().empty(), "a failed compile says why");
      return 0;
    }
    const st::Graph& g = r.program->graph;
    for (st::NodeId id = 0; id < g.size(); ++id)
      for (int i = 0; i < g[id].num_args; ++i) require(g[id].arg(i) < id, "operands come before their users");
    require(!r.program->outputs.empty(), "a program has outputs");
    for (const st::Output& o : r.program->outputs)
      for (st::NodeId c : o.components) require(c < g.size(), "outputs name existing nodes");
  } catch (...) {
    st::fuzz::unexpected_exception("frontend_fuzzer");
  }
  return 0;
}
