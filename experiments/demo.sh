#!/usr/bin/env bash
# The main job: denoise a held-out test view of two bundled shaders with the shipped models
# (models/<shader>/: "ours", which reads the program trace, and the RGBx baseline, which
# reads colour and the shader's hand-picked features; both trained by the cpu preset of
# experiments/denoise/run.sh), and write out/demo/<shader>_side_by_side.png
# (1 spp | RGBx | ours | reference) with PSNR / SSIM / FLIP of each and the equal-time
# supersampling line. mandelbrot is cheap to render, so supersampling affords many samples in
# the networks' time; mandelbulb is not, so it affords one.
#
#   bash experiments/demo.sh [--shader mandelbrot|mandelbulb] [--index N]
#       --shader: one of the two (default both); --index: test view 'similar N' (0-19; default:
#       of the 20 similar views, the one with the median MSE ratio ours/RGBx in
#       experiments/denoise/RESULTS.md, seed 1)
#   bash experiments/demo.sh --train       # retrain the models first (cpu preset; an hour or
#                                          # more per model on a 2-core machine)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${BUILD:-build}
shaders="mandelbrot mandelbulb"
index=""
train=0
while (($#)); do
  case "$1" in
    --shader)
      [[ ${2:-} == mandelbrot || ${2:-} == mandelbulb ]] ||
        { echo "demo: --shader takes mandelbrot or mandelbulb (the shaders with shipped models)" >&2; exit 2; }
      shaders=$2; shift 2 ;;
    --index) index=$2; shift 2 ;;
    --train) train=1; shift ;;
    *) echo "demo: unknown argument '$1' (expected --shader NAME, --index N or --train)" >&2; exit 2 ;;
  esac
done
for tool in train infer denoise_report; do
  [[ -x "$build/apps/$tool" ]] || { echo "demo: $build/apps/$tool is not built; run: bash scripts/setup.sh" >&2; exit 1; }
done
out=out/demo
mkdir -p "$out"
start=$(date +%s)

median_view() {  # shader: the similar view of median MSE ratio ours/RGBx, seed 1
  case $1 in
    mandelbrot) echo 1 ;;
    mandelbulb) echo 16 ;;
  esac
}
# As experiments/denoise/run.sh trains them: mandelbulb takes the protocol scaled to what
# 2 cores can render (experiments/denoise/NOTES.md).
overrides() {  # shader
  case $1 in
    mandelbulb) echo "--spp 16 --epochs 12 --test-spp 64 --test-window 320" ;;
  esac
}

for shader in $shaders; do
  models=models/$shader
  if ((train)); then
    models=$out/models/$shader
    for features in rgbx trace; do
      echo "demo: training the $shader $features model (cpu preset; log $out/$shader-$features.train.log)"
      # shellcheck disable=SC2046  # the overrides are words
      "$build/apps/train" --shader "shaders/$shader.glsl" --task denoise --features "$features" --preset cpu \
        $(overrides "$shader") --out "$models/$features" --cache "$out/references/$shader" \
        2> "$out/$shader-$features.train.log" || { tail -5 "$out/$shader-$features.train.log" >&2; exit 1; }
      tail -1 "$out/$shader-$features.train.log"
    done
  fi
  view=${index:-$(median_view "$shader")}
  echo "demo: denoising test view 'similar $view' of shaders/$shader.glsl (the reference is rendered once, then cached)"
  "$build/apps/infer" --model "$models/rgbx" --test-set similar --index "$view" -o "$out/$shader-rgbx.exr" \
    --png "$out/$shader-rgbx.png" --ref-cache "$out/test_references" --no-supersampling | sed 's/^/  RGBx: /'
  "$build/apps/infer" --model "$models/trace" --test-set similar --index "$view" -o "$out/$shader-ours.exr" \
    --png "$out/$shader-ours.png" --ref-cache "$out/test_references" --baseline "$out/$shader-rgbx.exr" \
    --side-by-side "$out/${shader}_side_by_side.png" --metrics-json "$out/$shader-metrics.json" | sed 's/^/  ours: /'
  echo "demo: the picture is $out/${shader}_side_by_side.png"
  if ((!train)); then
    echo "demo: these models over all 30 test views (experiments/denoise/runs/cpu/$shader, seed 1):"
    "$build/apps/denoise_report" --runs experiments/denoise/runs/cpu --preset cpu --shaders "$shader" \
      --include-unfinished --no-curves | grep -A2 -m1 '^| shader | seed | images' | sed 's/^/  /'
  fi
done
echo "demo: done in $(( $(date +%s) - start )) s"
echo "demo: every shader, every trained seed, the per-group and hit/miss tables: experiments/denoise/RESULTS.md (cpu preset)"
