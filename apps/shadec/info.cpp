// shadec info FILE: what the compiler made of a shader: node counts by op, outputs,
// inputs read, unrolled loops, black-box calls, candidate trace length; --graph prints the
// text form of the graph, --dot Graphviz. The trace-pass section prints the trace length
// after each pass and under each subsampling strategy; --manifest lists every channel.
//
// Layout for extension: options are gathered in InfoOptions, each report section is one
// print_* function, and shadec_info() runs them in order.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "apps/lib/cli.h"
#include "apps/lib/load_shader.h"
#include "apps/shadec/commands.h"
#include "compiler/compile.h"
#include "compiler/graph_text.h"
#include "compiler/passes/loop_classes.h"
#include "compiler/passes/pipeline.h"
#include "compiler/passes/subsample.h"
#include "compiler/trace_manifest.h"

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
    case InputKind::QuadParity: return "quad parity";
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

// ---- trace passes (owner: trace passes) -----------------------------------------------

struct TraceInfoOptions {
  std::string trace = "uniform";  // STRATEGY[:TARGET]
  int target = kDefaultTraceLength;
  std::vector<std::string> disabled_passes;
  std::string dump_after, trace_order = "program";
  bool time_passes = false, emulate_branches = false, manifest = false;
  std::string importance;  // adds the ranked strategies to the strategy table
};

void add_trace_options(CLI::App& app, TraceInfoOptions& t) {
  app.add_option("--trace", t.trace,
                 "trace strategy STRATEGY[:TARGET]: " + trace_strategy_forms() + " (default uniform)");
  app.add_option("--trace-target", t.target, "target trace length")->capture_default_str();
  app.add_option("--disable-pass", t.disabled_passes, "switch a trace pass off (repeatable)");
  app.add_option("--dump-after", t.dump_after, "print the program and trace after this trace pass");
  app.add_flag("--time-passes", t.time_passes, "print the time each trace pass took");
  app.add_flag("--emulate-branches", t.emulate_branches, "zero trace values of branches not taken (Appendix G)");
  app.add_option("--trace-order", t.trace_order, "program (default) or depth_first (the paper's)");
  app.add_flag("--manifest", t.manifest, "list every final trace channel: index, source, variable, loop, class");
  app.add_option("--importance", t.importance, "importance file: adds the ranked strategies to the table");
}

TracePipelineOptions pipeline_options(const TraceInfoOptions& t) {
  TracePipelineOptions o;
  o.target = t.target;
  o.strategy = split_strategy_and_target(t.trace, &o.target);
  o.disabled_passes = t.disabled_passes;
  o.dump_after = t.dump_after;
  o.time_passes = t.time_passes;
  o.emulate_branches = t.emulate_branches;
  o.trace_order = t.trace_order;
  return o;
}

// Runs the trace passes on a copy of `p`; returns the final program.
Program run_passes_on_copy(const Program& p, const TracePipelineOptions& o, std::vector<PassReport>* reports,
                           std::ostream* log) {
  Program copy = p;
  std::vector<PassReport> r = run_trace_passes(copy, o, log);
  if (reports) *reports = std::move(r);
  return copy;
}

void print_trace_passes(const Program& p, const TraceInfoOptions& t) {
  const TracePipelineOptions o = pipeline_options(t);
  std::vector<PassReport> reports;
  run_passes_on_copy(p, o, &reports, &std::cout);
  std::cout.flush();
  std::printf("trace passes (strategy %s, target %d%s):\n", o.strategy.c_str(), o.target,
              o.emulate_branches ? ", branch emulation" : "");
  std::printf("  %-14s %10s %10s %10s  %s\n", "pass", "length", "removed", "ms", "note");
  std::printf("  %-14s %10zu\n", "(candidates)", p.trace.size());
  for (const PassReport& r : reports)
    std::printf("  %-14s %10zu %10zu %10.2f  %s\n", r.pass.c_str(), r.trace_length_after, r.removed, r.millis,
                r.note.c_str());

  const std::vector<std::string> strategies = trace_strategy_examples(t.importance);
  std::printf("trace length under each strategy (target %d):\n", o.target);
  for (const std::string& s : strategies) {
    TracePipelineOptions so = o;
    so.strategy = s;
    so.dump_after.clear();
    so.time_passes = false;
    std::vector<PassReport> r;
    run_passes_on_copy(p, so, &r, nullptr);
    const PassReport& sub = r[r.size() - 2];  // the subsample pass (emulation comes last)
    std::printf("  %-14s %10zu  %8.1f ms  %s\n", s.c_str(), r.back().trace_length_after, sub.millis, sub.note.c_str());
  }
}

// One line per loop site (unrolled instances of the same source loop grouped): what the
// Appendix A rules detect, the pragma, and the loop-carried variables' kinds.
void print_loop_classes(const Program& p, const std::string& file) {
  if (p.loops.empty()) return;
  auto name = [](LoopClassOverride c) {
    return c == LoopClassOverride::Iterative ? "iterative" : c == LoopClassOverride::Plain ? "plain" : "auto";
  };
  struct Site { std::string text; size_t count = 0; };
  std::vector<Site> sites;
  for (size_t l = 0; l < p.loops.size(); ++l) {
    const LoopInfo& li = p.loops[l];
    const LoopClassification c = classify_loop(p, static_cast<int>(l));
    std::string text = file + ":" + std::to_string(li.loc.line) + ":" + std::to_string(li.loc.col) + "  detected " +
                       name(c.detected) + ", pragma " + name(li.override_class) + " -> " + name(c.loop_class) + "  [";
    for (size_t v = 0; v < li.carried.size(); ++v)
      text += (v ? ", " : "") + li.carried[v].name + (li.carried[v].used_after_loop ? "*" : "") + " " +
              std::string(loop_variable_kind_name(c.variables[v]));
    text += "]";
    auto same = [&](const Site& s) { return s.text == text; };
    if (auto it = std::find_if(sites.begin(), sites.end(), same); it != sites.end()) ++it->count;
    else sites.push_back({text, 1});
  }
  std::printf("loop classes (* = output variable):\n");
  for (const Site& s : sites) std::printf("  %zux %s\n", s.count, s.text.c_str());
}

void print_trace_manifest(const Program& p, const TraceInfoOptions& t) {
  const Program final_program = run_passes_on_copy(p, pipeline_options(t), nullptr, nullptr);
  const std::vector<TraceChannel> channels = trace_manifest(final_program);
  std::printf("%-6s %-28s %-20s %-10s %5s %5s %s\n", "index", "source", "variable", "op", "loop", "iter", "class");
  for (const TraceChannel& c : channels)
    std::printf("%-6d %-28s %-20s %-10s %5d %5d %s\n", c.index, c.source.c_str(),
                c.variable.empty() ? "-" : c.variable.c_str(), c.op.c_str(), c.loop, c.iteration,
                c.loop_class.empty() ? "-" : c.loop_class.c_str());
}

}  // namespace

int shadec_info(int argc, char** argv) {
  CLI::App app{"Show what the compiler made of a shader", "shadec info"};
  InfoOptions opt;
  app.add_option("file", opt.file, "shader file (.glsl)")->required();
  app.add_option("-D,--define", opt.defines, "preprocessor definition NAME or NAME=VALUE");
  app.add_flag("--graph", opt.graph, "print the SSA graph in text form");
  app.add_flag("--dot", opt.dot, "print the SSA graph as Graphviz dot");
  std::string fp(fp_mode_name(CompileOptions{}.fp_mode));
  add_fp_option(app, fp);
  TraceInfoOptions trace_opt;
  add_trace_options(app, trace_opt);
  if (const auto code = parse_command_line(app, argc, argv)) return *code;
  return run_command("shadec info", [&] {
    ShaderLoadOptions load;
    load.compile = compile_options_from_defines(opt.defines);
    load.compile.fp_mode = fp_mode_of(fp);
    const LoadedShader shader = load_shader(opt.file, load);
    std::fputs(shader.warnings.c_str(), stderr);
    const Program& p = shader.program;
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
    if (trace_opt.manifest) print_trace_manifest(p, trace_opt);
    else print_loop_classes(p, opt.file), print_trace_passes(p, trace_opt);
    return 0;
  });
}

}  // namespace st
