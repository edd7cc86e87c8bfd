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

preset=cpu seeds=1 build=build threads=0
while (($#)); do
  case $1 in
    --preset) preset=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    *) echo "run.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
for tool in train infer; do
  [[ -x "$build/apps/$tool" ]] || { echo "run.sh: $build/apps/$tool is not built (bash scripts/setup.sh)" >&2; exit 1; }
done
runs=experiments/boids/runs/$preset
report=experiments/boids/report/$preset
logs=out/boids/$preset
mkdir -p "$runs" "$logs"

finished() {  # model directory
  [[ -f "$1/config.json" && -f "$1/log.csv" ]] || return 1
  local planned done_epochs
  planned=$(grep -o '"epochs": [0-9]*' "$1/config.json" | grep -o '[0-9]*$')
  done_epochs=$(($(grep -c . "$1/log.csv") - 1))
  ((done_epochs >= planned))
}

models=()
for seed in $seeds; do
  for features in trace io; do
    model=$runs/$features-s$seed
    models+=("$model")
    if finished "$model"; then
      rm -f "$model/last.ckpt"
      continue
    fi
    echo "== boids: training $features (seed $seed), log $logs/$features-s$seed.log" >&2
    "$build/apps/train" --task boids --features "$features" --preset "$preset" --seed "$seed" --out "$model" \
      --threads "$threads" 2> "$logs/$features-s$seed.log" ||
      { echo "run.sh: training $model failed, see $logs/$features-s$seed.log" >&2; tail -3 "$logs/$features-s$seed.log" >&2; exit 1; }
    tail -1 "$logs/$features-s$seed.log" >&2
    rm -f "$model/last.ckpt"  # finished: best.ckpt is what is scored, and the log says it is done
  done
done

echo "== boids: scoring ${models[*]}" >&2
compare=()
for m in "${models[@]:1}"; do compare+=(--compare "$m"); done
"$build/apps/infer" --model "${models[0]}" "${compare[@]}" --report "$report" --threads "$threads" \
  > "$logs/report.md" 2> "$logs/report.log"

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
