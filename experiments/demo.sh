#!/usr/bin/env bash
# The main job: denoise a held-out test view of the bundled mandelbrot shader with the two
# shipped models (models/mandelbrot/: "ours", which reads the program trace, and the RGBx
# baseline, which reads colour and depth; both trained by the cpu preset of
# experiments/denoise/run.sh), and write out/demo/mandelbrot_side_by_side.png
# (1 spp | RGBx | ours | 1000-spp reference) with PSNR / SSIM / FLIP of each and the
# equal-time supersampling line.
#
#   bash experiments/demo.sh [--index N]   # test view 'similar N' (0-19; default 1: of the 20
#                                          # similar views, the one with the median MSE ratio
#                                          # ours/RGBx in experiments/denoise/RESULTS.md)
#   bash experiments/demo.sh --train       # retrain both models first (cpu preset, about
#                                          # 40 min each on an idle 2-core machine)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${BUILD:-build}
index=1
train=0
while (($#)); do
  case "$1" in
    --index) index=$2; shift 2 ;;
    --train) train=1; shift ;;
    *) echo "demo: unknown argument '$1' (expected --index N or --train)" >&2; exit 2 ;;
  esac
done
for tool in train infer denoise_report; do
  [[ -x "$build/apps/$tool" ]] || { echo "demo: $build/apps/$tool is not built; run: bash scripts/setup.sh" >&2; exit 1; }
done
out=out/demo
mkdir -p "$out"
start=$(date +%s)
models=models/mandelbrot
if ((train)); then
  models=$out/models
  for features in rgbx trace; do
    echo "demo: training the $features model (cpu preset; log $out/$features.train.log)"
    "$build/apps/train" --shader shaders/mandelbrot.glsl --task denoise --features "$features" --preset cpu \
      --out "$models/$features" --cache "$out/references" 2> "$out/$features.train.log" ||
      { tail -5 "$out/$features.train.log" >&2; exit 1; }
    tail -1 "$out/$features.train.log"
  done
fi
echo "demo: denoising test view 'similar $index' of shaders/mandelbrot.glsl (960x640; the 1000-spp reference is rendered once, then cached)"
"$build/apps/infer" --model "$models/rgbx" --test-set similar --index "$index" -o "$out/rgbx.exr" --png "$out/rgbx.png" \
  --ref-cache "$out/test_references" --no-supersampling | sed 's/^/  RGBx: /'
"$build/apps/infer" --model "$models/trace" --test-set similar --index "$index" -o "$out/ours.exr" --png "$out/ours.png" \
  --ref-cache "$out/test_references" --baseline "$out/rgbx.exr" --side-by-side "$out/mandelbrot_side_by_side.png" \
  --metrics-json "$out/metrics.json" | sed 's/^/  ours: /'
echo "demo: done in $(( $(date +%s) - start )) s; the picture is $out/mandelbrot_side_by_side.png"
if ((!train)); then
  echo "demo: these models over all 30 test views (experiments/denoise/runs/cpu/mandelbrot, seed 1):"
  "$build/apps/denoise_report" --runs experiments/denoise/runs/cpu --preset cpu --shaders mandelbrot \
    --include-unfinished --no-curves | grep -A2 -m1 '^| shader | seed | images' | sed 's/^/  /'
fi
echo "demo: every trained seed and the per-group and hit/miss tables: experiments/denoise/RESULTS.md (cpu preset)"
