#!/usr/bin/env bash
# The ablations of the denoising input pipeline (issue 14 §1) at the quick preset: the
# released protocol ("base": every item on) and one variant per item with that item off,
# each trained and scored by run.sh into runs/quick-<variant>/, then the table of
# experiments/denoise/NOTES.md on stdout.
#
#   experiments/denoise/ablations.sh [--shader mandelbrot] [--seeds "1 2"] [--table-only]
#
# Variants that change only ours train only ours and are compared with the base's RGBx of
# the same seed. Finished models are skipped (run.sh), so a rerun only prints the table.
set -euo pipefail
cd "$(dirname "$0")/../.."

shader=mandelbrot
seeds="1 2"
table_only=0
while (($#)); do
  case "$1" in
    --shader) shader=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --table-only) table_only=1; shift ;;
    *) echo "ablations.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done

released=(--trace shader --lr-schedule cosine --warmup 30)
# variant | item turned off (for the table) | run.sh arguments
variants=(
  "no_rgbx_in_trace|ours includes RGBx (subsampling keeps colour and aux, RGBx inputs appended)|${released[*]} --ablate-rgbx-in-trace --features trace"
  "uniform_trace|the released trace subsampling (stratified; off: uniform)|--lr-schedule cosine --warmup 30 --trace uniform --features trace"
  "no_whitening_edges|the released whitening edge cases|${released[*]} --ablate-whitening-edges --features trace"
  "constant_lr|warm-up and cosine decay (off: constant rate)|--trace shader"
)

run() {  # variant, run.sh arguments...
  local variant=$1; shift
  # shellcheck disable=SC2068  # the arguments are words
  experiments/denoise/run.sh --preset quick --shaders "$shader" --seeds "$seeds" --variant "$variant" $@
}

if ((!table_only)); then
  run base "${released[@]}"
  for v in "${variants[@]}"; do
    IFS='|' read -r name _ args <<< "$v"
    run "$name" "$args"
  done
fi

runs=experiments/denoise/runs
table=()
for v in "${variants[@]}"; do
  IFS='|' read -r name item _ <<< "$v"
  table+=(--ablation "$item=$runs/quick-$name/$shader")
done
build/apps/denoise_report --ablation-base "$runs/quick-base/$shader" "${table[@]}"
