#!/usr/bin/env bash
# How far each test view lies outside the training distribution, as the networks see it: the
# share of a model's whitened inputs beyond the range measured on its training data (infer
# prints it), for the rgbx and trace models of one shader and seed over the 30 test views,
# set beside the per-view MSE ratio ours/RGBx from their scores (run.sh must have scored them).
#
#   experiments/denoise/outside_range.sh SHADER [SEED] [--preset P] [--build DIR]
#
# Writes experiments/denoise/runs/<preset>/<shader>/outside_range-s<seed>.csv and prints the
# mean share per test group and its correlation with the MSE ratio over the 30 views.
set -euo pipefail
cd "$(dirname "$0")/../.."

shader=${1:?usage: outside_range.sh SHADER [SEED] [--preset P] [--build DIR]}
shift
seed=1
[[ $# -gt 0 && $1 != --* ]] && { seed=$1; shift; }
preset=cpu build=build
while (($#)); do
  case $1 in
    --preset) preset=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    *) echo "outside_range.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
runs=experiments/denoise/runs/$preset/$shader
for f in rgbx trace; do
  [[ -d $runs/$f-s$seed/tests ]] || { echo "outside_range.sh: $runs/$f-s$seed has no scores (run.sh first)" >&2; exit 1; }
done
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

mse() { awk -F, 'NR == 1 { for (k = 1; k <= NF; ++k) c[$k] = k } NR == 2 { print $c["ours_mse"] }' "$1"; }

table=$runs/outside_range-s$seed.csv
{
  echo "group,index,rgbx_outside,trace_outside,mse_ratio"
  for group in similar closer farther; do
    n=5
    [[ $group == similar ]] && n=20
    for ((i = 0; i < n; i++)); do
      row="$group,$i"
      for f in rgbx trace; do
        # The share over every input channel (infer's "outside_range"), as a percentage.
        "$build/apps/infer" --model "$runs/$f-s$seed" --test-set "$group" --index "$i" --precision fp32 \
          -o "$scratch/out.exr" --metrics-json "$scratch/out.json" > /dev/null
        row+=,$(grep -o '"outside_range": [-0-9.e+]*' "$scratch/out.json" | awk '{ print 100 * $2 }')
      done
      echo "$row,$(awk -v a="$(mse "$runs/trace-s$seed/tests/$group$i.csv")" -v b="$(mse "$runs/rgbx-s$seed/tests/$group$i.csv")" \
        'BEGIN { print a / b }')"
    done
  done
} > "$table.tmp"
mv "$table.tmp" "$table"
echo "wrote $table"

awk -F, 'NR > 1 {
    n[$1]++; r[$1] += $3; t[$1] += $4
    N++; x += $4; y += $5; xx += $4 * $4; yy += $5 * $5; xy += $4 * $5
    X += $3; XX += $3 * $3; XY += $3 * $5
  }
  END {
    printf "share of whitened inputs beyond their training range (mean per group):\n"
    split("similar closer farther", order, " ")
    for (k = 1; k <= 3; ++k) { g = order[k]; printf "  %-8s rgbx %5.2f%%  trace %5.2f%%\n", g, r[g] / n[g], t[g] / n[g] }
    cor = (N * xy - x * y) / sqrt((N * xx - x * x) * (N * yy - y * y))
    cor_rgbx = (N * XY - X * y) / sqrt((N * XX - X * X) * (N * yy - y * y))
    printf "correlation with the MSE ratio ours/RGBx over the %d views: trace share %.2f, rgbx share %.2f\n", N, cor, cor_rgbx
  }' "$table"
