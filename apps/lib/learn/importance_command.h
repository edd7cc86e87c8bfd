// `infer --importance FILE.txt`: which trace channels a trained model relies on (paper §6.1).
// For each chosen test image it renders the model's 1-spp input and the test reference (the
// same ones infer scores), computes the Taylor importance of every input channel
// (importance.h), and averages over the images. It writes the importance file that
// `--trace ranked:FILE` reads (importance_file.h), a bar chart of the top channels with
// their source lines (FILE.png unless --importance-plot says otherwise) and prints the top
// ten. Progress goes to stderr.
#pragma once

#include "apps/lib/learn/infer_command.h"

namespace st {

// The options of InferOptions it uses: model, shader, test_set (similar by default) or
// camera_seed, index (the first image) and images (how many; 0 = the rest of the test set),
// ref_cache (test references are rendered into it or read back; without it they are rendered
// and not kept), importance, importance_plot, importance_top, threads. Refuses, before any
// work, a denoising output (-o and the like), a model that is not a trace model, and output
// files that cannot be written; writes both files after the work. Returns the exit status.
int run_importance(const InferOptions& o);

}  // namespace st
