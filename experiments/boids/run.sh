#!/usr/bin/env bash
# The boids experiment (paper §5.4, Figure 7): for each seed, train ours (the coarse step's
# program trace) and the I/O baseline (the coarse step's input and output states, the first
# layer widened to as many weights) on the same trajectories, score both against the naive
# coarse step on the same test starts, and write experiments/boids/RESULTS.md.
#
#   experiments/boids/run.sh [--preset cpu] [--seeds "1 2"] [--build build] [--threads N]
#
# Committed, small: runs/<preset>/<features>-s<seed>/ (config.json, whitening.txt, best.ckpt,
# log.csv, loss.png; last.ckpt while a model is unfinished) and report/<preset>/ (CSV tables,
# the two Figure 7 plots, summary.md). The trajectories are regenerated from the data seed.
# A finished model is not trained again; an interrupted one resumes from its last epoch.
set -euo pipefail
cd "$(dirname "$0")/../.."

. experiments/lib/simulation_runs.sh
simulation_runs boids "$@"

{
  echo "# Boids results"
  echo
  echo "Paper §5.4 and Figure 7: a network corrects a coarse simulation step of m fine steps"
  echo "(m/120 s) of a flock of 40 boids. Ours reads the coarse step's program trace, the I/O"
  echo "baseline its input and output states (its first layer widened to as many weights); both"
  echo "predict a correction of the coarse output. Trained on m in [20, 64] drawn with"
  echo "P(m) ∝ 1.055^−m; tested on single steps of m = 1…128 from the same test starts, and on"
  echo "rollouts of coarse steps of m = 20. Error: mean squared difference to the fine simulation"
  echo "with positions and velocities each divided by their standard deviation over the"
  echo "training trajectories. Protocol: \`apps/lib/sim/boids_config.h\` (preset \`$preset\`)."
  echo
  echo "Produced by \`experiments/boids/run.sh --preset $preset --seeds \"$seeds\"\` on $(date -u +%Y-%m-%d)."
  echo
  cat "$report/summary.md"
  echo
  echo "Error against the step multiplier (the training range between the grey lines; log scale):"
  echo
  echo "![error by step](report/$preset/error_by_step.png)"
  echo
  echo "One rollout from one test start, its first 80 steps (end points as squares): fine simulation, coarse steps, and each model:"
  echo
  echo "![rollout](report/$preset/rollout.png)"
  echo
  echo "Learning curves: \`runs/$preset/<features>-s<seed>/loss.png\`. Tables: \`report/$preset/single_step.csv\`, \`rollout.csv\`."
  echo
  echo "What these figures show and what they do not, and how the protocol departs from the paper's: [NOTES.md](NOTES.md)."
} > experiments/boids/RESULTS.md
echo "wrote experiments/boids/RESULTS.md" >&2
