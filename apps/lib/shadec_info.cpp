// shadec info FILE: what the compiler made of a shader: node counts by op, outputs,
// inputs read, unrolled loops, black-box calls, candidate trace length; --graph prints the
// text form of the graph, --dot Graphviz.
//
// Layout for extension: options are gathered in InfoOptions, each report section is one
// print_* function, and shadec_info() runs them in order.
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "apps/lib/shadec_commands.h"
#include "compiler/compile.h"
#include "compiler/graph_text.h"

namespace st {

namespace {

struct InfoOptions {
  std::string file;
  std::vector<std::string> defines;
  bool graph = false;
  bool dot = false;
};

const char* input_kind_name(InputKind k) {
  switch (k) {
    case InputKind::Uniform: return "uniform";
    case InputKind::FragCoord: return "fragcoord";
    case InputKind::PerPixel: return "per-pixel";
  }
  return "?";
}

void print_node_counts(const Program& p) {
  std::map<std::string, size_t> by_op;
  for (const Node& n : p.graph.nodes) ++by_op[std::string(op_name(n.op))];
  std::printf("nodes: %zu\n", p.graph.size());
  for (const auto& [op, count] : by_op) std::printf("  %-12s %zu\n", op.c_str(), count);
}

void print_outputs(const Program& p) {
  std::printf("outputs: %zu\n", p.outputs.size());
  for (const Output& o : p.outputs) std::printf("  %s (%zu components)\n", o.name.c_str(), o.components.size());
}

void print_inputs(const Program& p) {
  std::printf("inputs: %zu\n", p.inputs.size());
  for (const InputSlot& in : p.inputs)
    std::printf("  %s.%d %s %s\n", in.name.c_str(), in.component, input_kind_name(in.kind),
                std::string(type_name(in.type)).c_str());
  if (!p.textures_used.empty()) {
    std::printf("textures:");
    for (int c : p.textures_used) std::printf(" iChannel%d", c);
    std::printf("\n");
  }
}

void print_loops(const Program& p, const std::string& file) {
  std::printf("loops: %zu\n", p.loops.size());
  for (size_t l = 0; l < p.loops.size(); ++l) {
    const LoopInfo& li = p.loops[l];
    size_t used_after = 0;
    for (const CarriedValue& cv : li.carried) used_after += cv.used_after_loop;
    std::printf("  loop %zu at %s:%u:%u: %d iterations, %zu carried values (%zu used after the loop)", l, file.c_str(),
                li.loc.line, li.loc.col, li.iterations, li.carried.size(), used_after);
    if (li.parent >= 0) std::printf(", inside loop %d iteration %d", li.parent, li.parent_iteration);
    if (li.override_class != LoopClassOverride::Auto)
      std::printf(", class %s", li.override_class == LoopClassOverride::Iterative ? "iterative" : "plain");
    std::printf("\n");
  }
}

void print_blackboxes(const Program& p) {
  std::map<std::string, size_t> by_fn;
  for (const BlackBoxCall& b : p.blackbox_calls) ++by_fn[b.function];
  std::printf("black-box calls: %zu\n", p.blackbox_calls.size());
  for (const auto& [fn, count] : by_fn) std::printf("  %-14s %zu\n", fn.c_str(), count);
}

void print_trace(const Program& p) { std::printf("candidate trace length: %zu\n", p.trace.size()); }

}  // namespace

int shadec_info(int argc, char** argv) {
  CLI::App app{"Show what the compiler made of a shader", "shadec info"};
  InfoOptions opt;
  app.add_option("file", opt.file, "shader file (.glsl)")->required();
  app.add_option("-D,--define", opt.defines, "preprocessor definition NAME or NAME=VALUE");
  app.add_flag("--graph", opt.graph, "print the SSA graph in text form");
  app.add_flag("--dot", opt.dot, "print the SSA graph as Graphviz dot");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  CompileOptions options;
  for (const std::string& d : opt.defines) {
    size_t eq = d.find('=');
    options.defines.emplace_back(d.substr(0, eq), eq == std::string::npos ? "1" : d.substr(eq + 1));
  }
  CompileResult r = compile_file(opt.file, options);
  std::fputs(r.format_diagnostics().c_str(), stderr);
  if (!r.ok()) return 1;
  const Program& p = *r.program;
  if (opt.dot) {
    std::fputs(graph_to_dot(p).c_str(), stdout);
    return 0;
  }
  if (opt.graph) {
    std::fputs(graph_to_text(p).c_str(), stdout);
    return 0;
  }
  std::printf("shader: %s\n", opt.file.c_str());
  print_node_counts(p);
  print_outputs(p);
  print_inputs(p);
  print_loops(p, opt.file);
  print_blackboxes(p);
  print_trace(p);
  return 0;
}

}  // namespace st
