// Pass "subsample": brings the trace to a target length (paper §3.2, §6.2).
//
// Strategies (TracePipelineOptions::strategy):
//   full         keep everything
//   uniform      every n-th channel in trace order, n chosen so the length is closest to the
//                target; when no integer n lands within 5% of the target, evenly spaced
//                positions with a fractional stride (exactly `target` channels)
//   stratified[:K]  one channel drawn uniformly at random (fixed seed) from every block of
//                K consecutive channels, K chosen as uniform's stride when not given: the
//                "uniform" subsampling of the paper's released implementation
//   loop:K       in every plain loop keep every K-th iteration (0, K, 2K, ...); `loop`
//                alone picks the largest K that still leaves at least the target
//   first, last, first_last
//                in every plain loop keep only the first / last / both iterations
//   mean_var     replace every plain loop's channels by the mean and variance of each of
//                its loop-carried variables over the iterations (new graph nodes)
//   cluster      greedy k-centre clustering of the channels by correlation over sample
//                pixels (cluster_channels.h); one representative per cluster
//   ranked:FILE  the `target` channels with the highest importance scores in FILE (Oracle);
//   ranked_low:FILE  the lowest (Opponent)
// Loops classified iterative already hold one iteration and are left alone. Loop-based
// strategies finish with `uniform` when still longer than the target.
//
// Every strategy but `full` keeps the program's outputs (colour and aux features) and
// counts them against the target: the strategy chooses target − |outputs| channels from the
// rest, and the outputs go back where they stood. So a trace model sees every value the
// RGBx baseline sees.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "compiler/passes/cluster_channels.h"
#include "compiler/passes/trace_util.h"

namespace st {

struct SubsampleStrategy {
  enum class Kind { Full, Uniform, Stratified, Loop, First, Last, FirstLast, MeanVar, Cluster, Ranked, RankedLow };
  Kind kind = Kind::Uniform;
  int k = 0;          // Loop: the stride in iterations; Stratified: the block size; 0 = automatic
  uint64_t seed = 0x5eed5;  // Stratified
  bool keep_outputs = true; // false: outputs are channels like any other (an ablation)
  std::string file;   // Ranked, RankedLow: importance file
  TraceSampler sampler;  // Cluster: the sample points; empty: the interpreter's random inputs
};

// Throws std::invalid_argument naming the strategy and the accepted forms.
SubsampleStrategy parse_subsample_strategy(const std::string& text);

// The accepted forms for help texts and errors: "uniform, stratified[:K], ... or full".
std::string trace_strategy_forms();
// One valid strategy of each kind, the importance-file ones only with a file given.
std::vector<std::string> trace_strategy_examples(const std::string& importance_file = "");

// The command-line form STRATEGY[:TARGET] ("uniform:300", "loop:4", "loop:4:300",
// "stratified:2", "stratified:2:150", "ranked:FILE:300"): a strategy that takes a parameter
// (loop, stratified, ranked, ranked_low) reads the first field after it as that parameter;
// a last field that is a positive integer after that is the target. Sets *target only when
// one is given. Throws std::invalid_argument when the strategy is not valid.
std::string split_strategy_and_target(const std::string& text, int* target);

// The integer stride n whose every-n-th selection of `length` channels is closest to `target`.
size_t uniform_stride(size_t length, size_t target);

// One position drawn from every block of k consecutive positions of [0, length).
std::vector<size_t> stratified_positions(size_t length, size_t k, uint64_t seed);

// Positions (into a list of `length`) that uniform subsampling keeps for `target`.
std::vector<size_t> uniform_positions(size_t length, size_t target);

// Importance scores per channel of the current trace, read from a text file: one
// "index score" pair or one bare score (for the next index) per line, '#' comments.
// Channels the file does not list score -infinity. Throws std::runtime_error naming the
// file and line on a malformed or out-of-range entry.
std::vector<double> read_importance_file(const std::string& path, size_t channels);

// Throws std::runtime_error when an importance file cannot be read.
PassOutcome subsample_trace(Program& program, const SubsampleStrategy& strategy, int target);

}  // namespace st
