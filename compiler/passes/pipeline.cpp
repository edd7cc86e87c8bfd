#include "compiler/passes/pipeline.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <stdexcept>
#include <unordered_map>

#include "compiler/passes/drop_affine_neighbours.h"
#include "compiler/passes/drop_blackbox_internals.h"
#include "compiler/passes/drop_constants.h"
#include "compiler/passes/drop_duplicates.h"
#include "compiler/passes/emulate_branches.h"
#include "compiler/passes/every_nth.h"
#include "compiler/passes/loop_classes.h"
#include "compiler/passes/subsample.h"
#include "compiler/passes/trace_order.h"
#include "compiler/passes/trace_text.h"
#include "compiler/validate.h"
#if __has_include("compiler/graph_text.h")
#include "compiler/graph_text.h"
#define SHADETRACE_HAVE_GRAPH_TEXT 1
#endif

namespace st {
namespace {

struct TracePass {
  std::string name;
  std::function<PassOutcome(Program&, const TracePipelineOptions&)> run;
};

// The pipeline, in order. every_nth thins the raw candidates, as the released
// implementation did before its de-duplication. Black boxes go before affine neighbours
// because an affine node whose operand is hidden in a black box must stay (it is then the
// only witness); loop classes go before subsampling so that strategies see iterative loops
// already reduced; emulation goes last so that only the final channels are wrapped.
const std::vector<TracePass>& trace_passes() {
  static const std::vector<TracePass> passes = {
      {"every_nth", [](Program& p, const TracePipelineOptions& o) { return keep_every_nth(p, o.every_nth); }},
      {"constants", [](Program& p, const TracePipelineOptions&) { return drop_constants(p); }},
      {"duplicates", [](Program& p, const TracePipelineOptions&) { return drop_duplicates(p); }},
      {"blackbox", [](Program& p, const TracePipelineOptions&) { return drop_blackbox_internals(p); }},
      {"affine", [](Program& p, const TracePipelineOptions&) { return drop_affine_neighbours(p); }},
      {"loop_classes", [](Program& p, const TracePipelineOptions&) { return classify_loops(p); }},
      {"order", [](Program& p, const TracePipelineOptions& o) { return order_trace(p, o.trace_order); }},
      {"subsample",
       [](Program& p, const TracePipelineOptions& o) {
         SubsampleStrategy strategy = parse_subsample_strategy(o.strategy);
         strategy.keep_outputs = o.keep_outputs;
         strategy.sampler = o.sample_trace;
         PassOutcome r = subsample_trace(p, strategy, o.target);
         r.note = o.strategy + " to " + std::to_string(o.target) + (r.note.empty() ? "" : ": " + r.note);
         return r;
       }},
      {"emulate",
       [](Program& p, const TracePipelineOptions& o) {
         if (!o.emulate_branches) return PassOutcome{0, "off (emulate_branches not set)"};
         return emulate_branches(p);
       }},
  };
  return passes;
}

void check_names(const TracePipelineOptions& options) {
  const std::vector<std::string>& names = trace_pass_names();
  auto known = [&](const std::string& n) { return std::find(names.begin(), names.end(), n) != names.end(); };
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
  for (const std::string& n : options.disabled_passes)
    if (!known(n)) throw std::invalid_argument("unknown trace pass '" + n + "' (passes: " + list + ")");
  if (!options.dump_after.empty() && !known(options.dump_after))
    throw std::invalid_argument("unknown trace pass '" + options.dump_after + "' for --dump-after (passes: " + list + ")");
  parse_subsample_strategy(options.strategy);  // fail before any work is done
  if (options.target < 1) throw std::invalid_argument("trace target length must be at least 1");
  if (options.every_nth < 1) throw std::invalid_argument("every_nth must be at least 1");
}

}  // namespace

const std::vector<std::string>& trace_pass_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const TracePass& p : trace_passes()) n.push_back(p.name);
    return n;
  }();
  return names;
}

namespace {

// Index of the subsample pass in `reports`; throws when they are not a whole pipeline run.
size_t subsample_report(const std::vector<PassReport>& reports) {
  for (size_t i = 1; i < reports.size(); ++i)
    if (reports[i].pass == "subsample") return i;
  throw std::invalid_argument("subsample_input: the pass reports do not include the subsample pass");
}

}  // namespace

std::vector<NodeId> subsample_input(const std::vector<PassReport>& reports) {
  return reports[subsample_report(reports) - 1].trace_after;
}

std::vector<long> subsample_input_positions(const std::vector<PassReport>& reports) {
  const size_t at = subsample_report(reports);
  std::unordered_map<NodeId, long> position;
  const std::vector<NodeId>& input = reports[at - 1].trace_after;
  for (size_t i = 0; i < input.size(); ++i) position.emplace(input[i], long(i));
  std::vector<long> positions;
  for (NodeId id : reports[at].trace_after) {
    const auto it = position.find(id);
    positions.push_back(it == position.end() ? -1 : it->second);
  }
  if (positions.size() != reports.back().trace_after.size())
    throw std::logic_error("a trace pass after subsample changed the number of channels");
  return positions;
}

std::vector<PassReport> run_trace_passes(Program& program, const TracePipelineOptions& options, std::ostream* log) {
  check_names(options);
  std::vector<PassReport> reports;
  for (const TracePass& pass : trace_passes()) {
    const bool disabled =
        std::find(options.disabled_passes.begin(), options.disabled_passes.end(), pass.name) != options.disabled_passes.end();
    PassReport report{pass.name, program.trace.size(), 0, 0.0, "disabled", {}};
    if (!disabled) {
      const auto start = std::chrono::steady_clock::now();
      const PassOutcome outcome = pass.run(program, options);
      report.millis = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
      report.trace_length_after = program.trace.size();
      report.removed = outcome.removed;
      report.note = outcome.note;
    }
    report.trace_after = program.trace;
    reports.push_back(std::move(report));
    if (options.validate_each_pass && !disabled)
      if (const std::vector<std::string> problems = validate(program); !problems.empty())
        throw std::logic_error("trace pass '" + pass.name + "' left the program invalid: " + problems.front() +
                               (problems.size() > 1 ? " (and " + std::to_string(problems.size() - 1) + " more)" : ""));
    if (log && pass.name == options.dump_after) {
#ifdef SHADETRACE_HAVE_GRAPH_TEXT
      *log << "# program after pass '" << pass.name << "'\n" << graph_to_text(program);
#endif
      *log << "# trace after pass '" << pass.name << "' (" << program.trace.size() << " channels)\n"
           << trace_to_text(program);
    }
  }
  if (log && options.time_passes) {
    *log << "# trace pass timings\n";
    double total = 0;
    for (const PassReport& r : reports) {
      char line[160];
      std::snprintf(line, sizeof line, "%-14s %10.3f ms  %8zu channels after  %8zu removed\n", r.pass.c_str(), r.millis,
                    r.trace_length_after, r.removed);
      *log << line;
      total += r.millis;
    }
    char line[64];
    std::snprintf(line, sizeof line, "%-14s %10.3f ms\n", "total", total);
    *log << line;
  }
  return reports;
}

}  // namespace st
