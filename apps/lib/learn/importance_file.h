// The importance file `infer --importance` writes and `--trace ranked:FILE` /
// `ranked_low:FILE` read (compiler/passes/subsample.h, read_importance_file): one
// "index score" line per trace channel the model saw, highest score first, each followed by a
// '#' comment naming the channel (source file:line:col, variable, loop iteration).
//
// The index is the channel's position in the trace as the subsample pass receives it
// (DenoiseScene::subsample_input: after every_nth, constants, duplicates, black boxes, affine
// neighbours, loop classes and the trace order), not the network's input channel: so a
// model trained on the full trace (strategy full) scores every channel a subsampling
// strategy can choose from, and a model trained on a subsampled trace scores the channels it
// saw, at the positions they came from. The same list is what a later `train --trace
// ranked:FILE` chooses from as long as the order and every_nth are the same; the header
// records both and the list's length. Network inputs that are not channels of that list (the
// jitter values, colour or aux features appended to the trace, mean_var summaries) are
// reported in comments only.
#pragma once

#include <string>
#include <vector>

#include "apps/lib/image/plot.h"
#include "apps/lib/learn/features.h"
#include "apps/lib/learn/shader_setup.h"

namespace st {

struct ScoredChannel {
  int input = 0;          // network input channel
  long trace_index = -1;  // position in DenoiseScene::subsample_input; -1 if it is not a channel of it
  double score = 0;
  std::string source;     // "file:line:col" for trace channels, "" otherwise
  std::string variable;   // the source variable (trace channels), else the layout's name ("jitter.n1")
  std::string op;         // the op of a trace channel ("Mul"), which names one without a variable
  int iteration = -1;     // loop iteration of a trace channel inside a loop, else -1
  // "file.glsl:12:5 z.x it 3" (the source without its directories; "(Mul)" for a value
  // without a variable name), or the layout's name for an input that is not a trace channel.
  std::string label() const;
  // As label() with the whole source path: the comment of the channel's line in the file.
  std::string description() const;
};

// Every input channel of `layout` (on `scene`) with its score `theta[c]`, sorted by
// descending score (ties: input order). Throws std::invalid_argument when theta has not one
// score per input channel.
std::vector<ScoredChannel> scored_channels(const DenoiseScene& scene, const FeatureLayout& layout,
                                           const std::vector<double>& theta);

// The file's text: `about` lines (what was measured: model, views) as comments, the meaning
// of the indices, the scored trace channels, then the other inputs as comments.
std::string format_importance_file(const DenoiseScene& scene, const std::vector<ScoredChannel>& channels,
                                   const std::vector<std::string>& about);

// A bar chart of the `top` highest-scoring channels, labelled with label().
PlotImage plot_importance(const std::vector<ScoredChannel>& channels, int top, const std::string& title);

}  // namespace st
