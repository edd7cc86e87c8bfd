#!/usr/bin/env bash
# Automatic against hand-made simplification (issue 17): for each suite shader with a
# hand-made simplified variant, `shadec simplify --versus` searches at the hand-made one's
# estimated cost and scores both on the same validation frames. Writes, per shader,
# results/<shader>/{pareto.tsv,pareto.png,log.txt,sheet.jpg} and the table RESULTS.md reads
# (results/summary.tsv). A shader whose pareto.tsv exists is skipped; delete it to redo.
#
#   experiments/simplify/run.sh [--shaders "mandelbrot bricks"] [--width 160] [--views 3]
set -euo pipefail
cd "$(dirname "$0")/../.."
shaders="mandelbrot bricks trippy_heart venice mandelbulb"
width=160 views=3
while (($#)); do
  case "$1" in
    --shaders) shaders="$2"; shift 2 ;;
    --width) width="$2"; shift 2 ;;
    --views) views="$2"; shift 2 ;;
    *) echo "run.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
shadec=build/apps/shadec
[ -x "$shadec" ] || { echo "run.sh: build first (scripts/setup.sh)" >&2; exit 1; }
out=experiments/simplify/results
scratch=out/simplify
mkdir -p "$out" "$scratch"

for s in $shaders; do
  dir="$out/$s"
  mkdir -p "$dir"
  if [ ! -f "$dir/pareto.tsv" ]; then
    echo "== $s: searching at the hand-made variant's cost" >&2
    "$shadec" simplify "shaders/$s.glsl" --versus "shaders/${s}_simplified.glsl" \
      -o "$scratch/$s/${s}_auto.glsl" --pareto "$scratch/$s/pareto.tsv" \
      --width "$width" --views "$views" 2> "$dir/log.txt" > "$dir/summary.txt" || true
    # A search that stops short of the budget still writes its table (and says so in the log).
    [ -f "$scratch/$s/pareto.tsv" ] || { cat "$dir/log.txt" >&2; exit 1; }
    cp "$scratch/$s/pareto.tsv" "$scratch/$s/pareto.png" "$dir/"
  fi
  # Contact sheet on a test camera, 16 spp: full | hand-made | automatic.
  if [ ! -f "$dir/sheet.jpg" ] && [ -f "$scratch/$s/${s}_auto.glsl" ]; then
    for v in full hand auto; do
      case $v in
        full) src="shaders/$s.glsl" ;;
        hand) src="shaders/${s}_simplified.glsl" ;;
        auto) src="$scratch/$s/${s}_auto.glsl" ;;
      esac
      "$shadec" render "$src" --settings "shaders/$s.json" --camera-seed 7 --split test_similar --spp 16 --no-trace \
        --width 480 --height 320 -o "$scratch/$s/$v.exr" --png "$scratch/$s/$v.png" 2>> "$dir/log.txt"
    done
    oiiotool "$scratch/$s/full.png" "$scratch/$s/hand.png" "$scratch/$s/auto.png" --mosaic 3x1 -o "$dir/sheet.jpg"
  fi
done

# One row per shader: the hand-made variant and the automatic one at (no more than) its cost.
{
  printf 'shader\thand_cost\thand_time\thand_flip\thand_mse\tauto_cost\tauto_time\tauto_flip\tauto_mse\tauto_steps\n'
  for s in $shaders; do
    t="$out/$s/pareto.tsv"
    [ -f "$t" ] || continue
    awk -F'\t' -v s="$s" '
      $1 == "versus" { hc = $2; ht = $3; hm = $4; hf = $5 }
      $1 ~ /^[0-9]+$/ { ac = $2; at = $3; am = $4; af = $5; n = $1 }
      END { printf "%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n", s, hc, ht, hf, hm, ac, at, af, am, n }' "$t"
  done
} > "$out/summary.tsv"
column -t -s $'\t' "$out/summary.tsv"
