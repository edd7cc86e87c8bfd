#!/usr/bin/env bash
# The fluid experiment (paper Appendix I, Figure 10): for each seed, train ours (the coarse
# step's program trace) and the I/O baseline (the coarse step's input and output states, the
# first layer widened to as many weights) on the same fine sequences of shaders/fluid.glsl,
# score both against the uncorrected coarse step on the same test steps, and write
# experiments/fluid/RESULTS.md.
#
#   experiments/fluid/run.sh [--preset cpu] [--seeds "1 2"] [--build build] [--threads N]
#
# Committed, small: runs/<preset>/<features>-s<seed>/ (config.json, whitening.txt, best.ckpt,
# log.csv, loss.png; last.ckpt while a model is unfinished) and report/<preset>/ (scores.csv,
# dye_mse_by_frame.csv, summary.md, comparison.png). The sequences are regenerated from the
# data seed. A finished model is not trained again; an interrupted one resumes from its last
# epoch.
set -euo pipefail
cd "$(dirname "$0")/../.."

. experiments/lib/simulation_runs.sh
simulation_runs fluid "$@"

{
  echo "# Fluid results"
  echo
  echo "Paper Appendix I and Figure 10: one coarse step of 10 fine steps (10/60 s) of a 2-D fluid"
  echo "on a periodic grid (\`shaders/fluid.glsl\`, our reconstruction: the paper's shader is not"
  echo "released), and a network that predicts from it the dye of each of the 10 fine frames and"
  echo "the fluid state (velocity, density, vorticity) at the end: 34 outputs per cell. Ours reads"
  echo "the coarse step's program trace, the I/O baseline the step's input and output states"
  echo "(7 + 7; its first layer widened to as many weights); both correct the same base (the dye"
  echo "blended from the start to the coarse step's end, the coarse state). Loss and score: the"
  echo "dye's mean squared error over the 10 frames plus the end state's (each channel in units of"
  echo "its variance over the test references); ꟻLIP of the dye averaged over the 10 frames."
  echo "Protocol: \`apps/lib/sim/fluid_config.h\` (preset \`$preset\`)."
  echo
  echo "Produced by \`experiments/fluid/run.sh --preset $preset --seeds \"$seeds\"\` on $(date -u +%Y-%m-%d)."
  echo
  cat "$report/summary.md"
  echo
  echo "The last of the 10 fine frames of one test step (each cell a 4×4 block): the coarse step, then each model, then the fine simulation:"
  echo
  echo "![comparison](report/$preset/comparison.png)"
  echo
  echo "Learning curves: \`runs/$preset/<features>-s<seed>/loss.png\`. Tables: \`report/$preset/scores.csv\`, \`dye_mse_by_frame.csv\`."
  echo
  echo "What these figures show and what they do not: [NOTES.md](NOTES.md)."
} > experiments/fluid/RESULTS.md
echo "wrote experiments/fluid/RESULTS.md" >&2
