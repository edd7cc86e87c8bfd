#!/usr/bin/env bash
# The denoising experiment (paper §5.1, Tables 1 and 3) at a stated scale: for every shader,
# train a `trace` ("ours") and an `rgbx` model, evaluate both on the test set (similar,
# closer, farther) against references, with equal-time supersampling, and write
# experiments/denoise/RESULTS.md.
#
#   experiments/denoise/run.sh --preset quick [--shaders "mandelbrot bricks"] [--build build]
#                              [--epochs N --tiles N ...]   (any further train overrides)
#
# Runs live in out/denoise/<preset>/<shader>/{trace,rgbx}; rerunning resumes unfinished
# training and reuses every cached reference. Errors are the means over the test images of
# 8-bit images: PSNR (dB), SSIM (scikit-image defaults, data range 1), FLIP (LDR, 67 ppd).
set -euo pipefail
cd "$(dirname "$0")/../.."

preset=quick
shaders="bricks gear mandelbrot mandelbulb oceanic trippy_heart venice"
build=build
threads=0
extra=()
while (($#)); do
  case "$1" in
    --preset) preset=$2; shift 2 ;;
    --shaders) shaders=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    *) extra+=("$1"); shift ;;
  esac
done
train="$build/apps/train"
infer="$build/apps/infer"
for tool in "$train" "$infer"; do
  [[ -x "$tool" ]] || { echo "run.sh: $tool not built (bash scripts/setup.sh)" >&2; exit 1; }
done

root="out/denoise/$preset"
mkdir -p "$root"
for shader in $shaders; do
  dir="$root/$shader"
  mkdir -p "$dir"
  shader_start=$(date +%s)
  for features in rgbx trace; do
    echo "== $shader: training $features" >&2
    "$train" --shader "shaders/$shader.glsl" --task denoise --features "$features" --preset "$preset" \
      --out "$dir/$features" --cache "$dir/references" --threads "$threads" "${extra[@]}" 2> "$dir/$features.train.log" ||
      { echo "run.sh: training $shader/$features failed, see $dir/$features.train.log" >&2; tail -3 "$dir/$features.train.log" >&2; continue 2; }
    tail -1 "$dir/$features.train.log" >&2
  done
  for features in rgbx trace; do
    for group in similar closer farther; do
      count=$(grep -o "\"test_$group\": [0-9]*" "$dir/$features/config.json" | grep -o '[0-9]*$')
      # Equal-time supersampling is measured against ours (the trace model) only.
      ss=(); [[ $features == trace ]] || ss=(--no-supersampling)
      for ((i = 0; i < count; i++)); do
        [[ -s "$dir/$features/test_${group}_$i.csv" ]] && continue  # evaluated by an earlier run
        "$infer" --model "$dir/$features" --test-set "$group" --index "$i" -o "$dir/$features/test_${group}_$i.exr" \
          --png "$dir/$features/test_${group}_$i.png" --ref-cache "$dir/test_references" --threads "$threads" \
          --metrics-csv "$dir/$features/test_${group}_$i.csv" "${ss[@]}" > "$dir/$features/test_${group}_$i.txt"
      done
    done
  done
  # Wall time spent on this shader, summed over runs (a rerun that resumes adds its part).
  echo $(( $(cat "$dir/wall_seconds" 2>/dev/null || echo 0) + $(date +%s) - shader_start )) > "$dir/wall_seconds"
done
total=0
for shader in $shaders; do total=$(( total + $(cat "$root/$shader/wall_seconds" 2>/dev/null || echo 0) )); done

# Means over the test images, per shader and model (CSV columns as infer --metrics-csv writes).
mean_of() {  # dir features column
  tail -q -n +2 "$1/$2"/test_*.csv 2>/dev/null | awk -F, -v c="$3" '{ s += $c; n++ } END { if (n) printf "%.4f", s / n; else printf "n/a" }'
}
results=experiments/denoise/RESULTS.md
{
  echo "# Denoising results ($preset preset)"
  echo
  echo "Produced by \`experiments/denoise/run.sh --preset $preset${extra[*]:+ ${extra[*]}}\` on $(date -u +%Y-%m-%d),"
  echo "$(nproc) cores (shared with other work while it ran: wall times are upper bounds);"
  echo "total wall time $((total / 60)) min. Means over the test images (similar, closer, farther; the evaluated"
  echo "window of each is the preset's test_window) of 8-bit images, each cell PSNR in dB / SSIM / FLIP (FLIP: lower"
  echo "is better). Equal-time supersampling uses as many"
  echo "samples per pixel as fit in the time of ours (shader with trace + whitening + network)."
  echo
  echo "| shader | 1 spp input | RGBx | ours | equal-time supersampling (spp) | ours FLIP / RGBx FLIP | wall |"
  echo "|---|---|---|---|---|---|---|"
  ratios=""
  for shader in $shaders; do
    dir="$root/$shader"
    if ! ls "$dir"/trace/test_*.csv > /dev/null 2>&1 || ! ls "$dir"/rgbx/test_*.csv > /dev/null 2>&1; then
      echo "| $shader | failed (see $dir/*.train.log) | | | | | |"
      continue
    fi
    rf=$(mean_of "$dir" rgbx 5); of=$(mean_of "$dir" trace 5)
    ratio=$(awk -v a="$of" -v b="$rf" 'BEGIN { if (b > 0) printf "%.0f%%", 100 * a / b; else print "n/a" }')
    ratios+=" ${ratio%\%}"
    echo "| $shader | $(mean_of "$dir" trace 6) / $(mean_of "$dir" trace 7) / $(mean_of "$dir" trace 8)" \
         "| $(mean_of "$dir" rgbx 3) / $(mean_of "$dir" rgbx 4) / $rf" \
         "| $(mean_of "$dir" trace 3) / $(mean_of "$dir" trace 4) / $of" \
         "| $(mean_of "$dir" trace 9) / $(mean_of "$dir" trace 10) / $(mean_of "$dir" trace 11) ($(mean_of "$dir" trace 12 | cut -d. -f1))" \
         "| $ratio | $(( $(cat "$dir/wall_seconds" 2>/dev/null || echo 0) / 60 )) min |"
  done
  # The paper's summary figure: the mean over shaders of ours/RGBx (its Table 1: 67%).
  mean_ratio=$(echo "$ratios" | awk '{ for (i = 1; i <= NF; i++) if ($i != "n/a") { s += $i; n++ } } END { if (n) printf "%.0f%% (%d shaders)", s / n, n; else print "n/a" }')
  echo "| mean | | | | | $mean_ratio | $((total / 60)) min |"
  [[ -f experiments/denoise/NOTES.md ]] && { echo; cat experiments/denoise/NOTES.md; }
} > "$results"
cat "$results"
