// The trace-selection pipeline: turns Program::trace (every candidate value, as the front
// end lowered it) into the final list of trace channels (paper §3.2, Appendices A and G).
//
// The passes run in one fixed, readable order (pipeline.cpp); each one is a free function
// in its own file under compiler/passes/ that reports how many channels it removed. Any
// pass can be switched off by name; the subsampling strategy and the emulation of branches
// and loops are options.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "compiler/ir.h"
#include "compiler/passes/cluster_channels.h"

namespace st {

// The target trace length of every tool unless told otherwise: the paper's (§3.2).
inline constexpr int kDefaultTraceLength = 200;

struct TracePipelineOptions {
  std::vector<std::string> disabled_passes;  // by pass name (see trace_pass_names())
  std::string strategy = "uniform";          // one of trace_strategy_forms() (subsample.h)
  int target = kDefaultTraceLength;          // target trace length
  int every_nth = 1;                         // keep every n-th candidate before de-duplication
  bool keep_outputs = true;                  // subsampling keeps colour and aux (subsample.h)
  TraceSampler sample_trace;                 // cluster's sample points (cluster_channels.h); empty: random inputs
  bool emulate_branches = false;             // Appendix G: zero values of branches not taken / finished loops
  std::string dump_after;                    // pass name, prints graph text after it
  bool time_passes = false;
  // Run compiler/validate.h after every pass and throw std::logic_error naming the pass
  // that left the program invalid (the tests set it).
  bool validate_each_pass = false;
  // Trace order before subsampling: "program" (node order, ours: a loop's iterations stay
  // together and channels follow the source, which is what a person reads in the manifest)
  // or "depth_first" (the paper's, §3.2: top-down from the outputs, docs/REPRODUCTION.md §2).
  std::string trace_order = "program";
};

struct PassReport {
  std::string pass;
  size_t trace_length_after;
  size_t removed;
  double millis;
  std::string note;
  std::vector<NodeId> trace_after;  // Program::trace as the pass left it (also when disabled)
};

// Runs every enabled pass in order on `program` (graph nodes may be appended: mean/variance
// summaries, emulation selects). Writes dumps and timings to `log` when asked for.
// Throws std::invalid_argument on an unknown pass name or strategy, std::runtime_error on
// an unreadable importance file.
std::vector<PassReport> run_trace_passes(Program& program, const TracePipelineOptions& options = {},
                                         std::ostream* log = nullptr);

// The trace the subsample pass received, the list an importance file indexes (subsample.h):
// read from `reports` of run_trace_passes.
std::vector<NodeId> subsample_input(const std::vector<PassReport>& reports);

// For each channel of the final trace, its position in subsample_input(reports), or -1 for
// a channel a pass created (mean_var's summaries). The passes after subsample (emulate) keep
// the number and order of the channels, so the final channel i is the one subsample left at i.
std::vector<long> subsample_input_positions(const std::vector<PassReport>& reports);

// The pass names, in pipeline order (the names --dump-after and disabled_passes accept).
const std::vector<std::string>& trace_pass_names();

}  // namespace st
