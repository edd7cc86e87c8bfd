#!/usr/bin/env bash
# Branch and loop emulation (paper Appendix G) at the quick preset: ours trained on traces in
# which a branch not taken and the iterations after a loop's exit hold 0 (train
# --emulate-branches, compiler/passes/emulate_branches.h) against ours on the compiler's
# default traces (both sides of every branch, every unrolled iteration), on texture_maps (a
# branch picks the texture, as the paper's TextureMaps) and mandelbrot (its escape loop).
# Both are measured against the same RGBx model; the table (denoise_report --ablation) goes to
# experiments/emulation/RESULTS.md.
#
#   experiments/emulation/run.sh [--shaders "texture_maps mandelbrot"] [--seeds "1 2"] [--table-only]
#
# Models are trained and scored by experiments/denoise/run.sh into runs/quick-emulated/ (with
# RGBx) and runs/quick-not_emulated/ (ours only); finished ones are skipped.
set -euo pipefail
cd "$(dirname "$0")/../.."

shaders="texture_maps mandelbrot"
seeds="1 2"
table_only=0
while (($#)); do
  case "$1" in
    --shaders) shaders=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --table-only) table_only=1; shift ;;
    *) echo "emulation/run.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done

released=(--trace shader --lr-schedule cosine --warmup 30)
runs=experiments/denoise/runs
here=experiments/emulation
if ((!table_only)); then
  for shader in $shaders; do
    experiments/denoise/run.sh --preset quick --shaders "$shader" --seeds "$seeds" --variant emulated --no-results \
      "${released[@]}" --emulate-branches
    experiments/denoise/run.sh --preset quick --shaders "$shader" --seeds "$seeds" --variant not_emulated \
      --no-results --features trace "${released[@]}"
  done
fi

{
  echo "# Branch and loop emulation (paper Appendix G)"
  echo
  echo "Produced by \`experiments/emulation/run.sh --shaders \"$shaders\" --seeds \"$seeds\"\` on $(date -u +%Y-%m-%d)"
  echo "at the quick preset with the released input pipeline. \"Off\" is ours on the compiler's default"
  echo "traces, \"on\" ours on emulated traces (0 in a branch not taken and after a loop's exit); both"
  echo "against the RGBx model of the emulated run (RGBx reads no trace). The paper found the two"
  echo "visually and quantitatively identical."
  for shader in $shaders; do
    echo
    echo "## $shader"
    echo
    build/apps/denoise_report --ablation-base "$runs/quick-emulated/$shader" \
      --ablation "branch and loop emulation=$runs/quick-not_emulated/$shader"
  done
} > "$here/RESULTS.md.tmp"
mv "$here/RESULTS.md.tmp" "$here/RESULTS.md"
echo "emulation/run.sh: $here/RESULTS.md written" >&2
