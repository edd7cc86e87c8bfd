#!/usr/bin/env bash
# Which subset of the trace to learn from (paper §6.2, Figure 8, Appendix J) at the quick
# preset: for each shader, a Full Trace model (and RGBx beside it), the channel importance of
# the Full Trace model on the similar test images (infer --importance, §6.1), then models on
# N = T/k channels for k in 2 4 8 16, chosen by Oracle (the most important), Uniform and
# Opponent (the least important). Every model is trained and scored by
# experiments/denoise/run.sh as its own variant (runs/quick-ts-*/<shader>/, committed like the
# other runs); the tables, the Appendix J tests and one Figure 8 plot per shader go to
# experiments/trace_analysis/RESULTS.md.
#
#   experiments/trace_analysis/run.sh [--shaders "mandelbrot trippy_heart"] [--divisors "2 4 8 16"]
#                                  [--seeds 1] [--threads N] [--table-only]
#
# Finished models are skipped and interrupted ones resume (run.sh), so a rerun goes on where
# the last one stopped. Times are those of `infer` while the study runs: on a machine shared
# with other work they are noisy, and the relative times say more than the absolute ones.
set -euo pipefail
cd "$(dirname "$0")/../.."

shaders="mandelbrot trippy_heart"
divisors="2 4 8 16"
seeds=1
threads=0
table_only=0
preset=quick
while (($#)); do
  case "$1" in
    --shaders) shaders=$2; shift 2 ;;
    --divisors) divisors=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --table-only) table_only=1; shift ;;
    *) echo "trace_analysis/run.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done

runs=experiments/denoise/runs
here=experiments/trace_analysis
variant() {  # name, run.sh arguments...
  local name=$1; shift
  experiments/denoise/run.sh --preset "$preset" --shaders "$shader" --seeds "$seeds" --threads "$threads" \
    --variant "$name" --no-results "$@"
}

if ((!table_only)); then
  for shader in $shaders; do
    variant ts-full --trace full
    first_seed=${seeds%% *}
    scores="$runs/$preset-ts-full/$shader/importance.txt"
    if [[ ! -s $scores ]]; then
      echo "== $shader: channel importance of the Full Trace model" >&2
      build/apps/infer --model "$runs/$preset-ts-full/$shader/trace-s$first_seed" --test-set similar \
        --importance "$scores" --ref-cache "out/denoise/$preset/$shader/test_references" --threads "$threads" >&2
    fi
    # T: the channels the subsampling strategies choose from (those the importance file lists).
    T=$(grep -cE '^[0-9]+ ' "$scores")
    for k in $divisors; do
      N=$((T / k))
      ((N >= 1)) || { echo "trace_analysis/run.sh: $shader: T = $T is too short for T/$k" >&2; continue; }
      variant "ts-oracle-$k" --features trace --trace "ranked:$scores:$N"
      variant "ts-uniform-$k" --features trace --trace "uniform:$N"
      variant "ts-opponent-$k" --features trace --trace "ranked_low:$scores:$N"
    done
  done
fi

{
  echo "# Which subset of the trace to learn from (paper §6.2, Figure 8, Appendix J)"
  echo
  echo "Produced by \`experiments/trace_analysis/run.sh --shaders \"$shaders\" --divisors \"$divisors\" --seeds \"$seeds\"\`"
  echo "on $(date -u +%Y-%m-%d) at the $preset preset (apps/lib/learn/denoise_config.h). T is the trace the"
  echo "subsampling strategies choose from; Oracle takes the N channels the Full Trace model's importance"
  echo "(§6.1, on the similar test images) ranks highest, Opponent the lowest, Uniform every (T/N)-th."
  echo "Relative error: test ꟻLIP over RGBx's (lower is better); relative time: shader with trace +"
  echo "whitening + network over the Full Trace model's, as \`infer\` measured it. In the plots x is"
  echo "log2(N/T) (0: the full trace)."
  echo
  build/apps/denoise_report --trace-study --runs "$runs" --preset "$preset" --shaders "$shaders" \
    --divisors "$divisors" --figures "$here"
} > "$here/RESULTS.md.tmp"
mv "$here/RESULTS.md.tmp" "$here/RESULTS.md"
echo "trace_analysis/run.sh: $here/RESULTS.md written" >&2
