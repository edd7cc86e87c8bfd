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

# RESULTS.md: a section per preset scored so far (report/<preset>/summary.md), this one's fresh.
{
  echo "# Fluid results"
  echo
  echo "Paper Appendix I and Figure 10: one coarse step of 10 fine steps (10/60 s) of a 2-D fluid"
  echo "on a periodic grid (\`shaders/fluid.glsl\`, our reconstruction: the paper's shader is not"
  echo "released), and a network that predicts from it the dye of each of the 10 fine frames and"
  echo "the fluid state (velocity, density, vorticity) at the end: 34 outputs per cell. Ours reads"
  echo "the coarse step's program trace, the I/O baseline the step's input and output states"
  echo "(7 + 7; its first layer widened to as many weights); both correct the same base (the dye"
  echo "blended from the start to the coarse step's end, the coarse state), the \"coarse\" row."
  echo "Score: the dye's mean squared error over the 10 frames plus the end state's (each channel in"
  echo "units of its variance over the test references); ꟻLIP of the dye averaged over the 10 frames."
  echo "Protocols: \`apps/lib/sim/fluid_config.h\` (\`cpu\`: the released loss; \`cpu_balanced\`:"
  echo "its dye term weighted 100). What these figures show and what they do not: [NOTES.md](NOTES.md)."
  for summary in experiments/fluid/report/*/summary.md; do
    scored=$(basename "$(dirname "$summary")")
    echo
    echo "## preset $scored"
    echo
    echo "Produced by \`experiments/fluid/run.sh --preset $scored\` (last run $(date -u -r "$summary" +%Y-%m-%d))."
    echo
    cat "$summary"
    echo
    echo "The last of the 10 fine frames of one test step (each cell a 4×4 block): the coarse step, then each model, then the fine simulation:"
    echo
    echo "![comparison](report/$scored/comparison.png)"
    echo
    echo "Learning curves: \`runs/$scored/<features>-s<seed>/loss.png\`. Tables: \`report/$scored/scores.csv\`, \`dye_mse_by_frame.csv\`."
  done
} > experiments/fluid/RESULTS.md
echo "wrote experiments/fluid/RESULTS.md" >&2
