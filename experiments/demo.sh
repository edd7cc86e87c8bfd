#!/usr/bin/env bash
# The main job: a quick denoising demo on the bundled mandelbrot shader. Trains an RGBx
# baseline and ours (the program trace) with a small protocol, denoises one test view and
# writes out/demo/mandelbrot_side_by_side.png (1 spp | RGBx | ours | reference), printing
# PSNR / SSIM / FLIP of each against the reference and the equal-time supersampling one.
# Rerunning reuses the trained models and cached references (delete out/demo to start over).
#
# Protocol: the quick preset (apps/lib/denoise_config.h: 64 tiles of 64^2, 10 epochs) with
# 64-sample references. Measured: about 4 min on the 2-core machine when it is not shared.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${BUILD:-build}
epochs=${DEMO_EPOCHS:-10}
tiles=${DEMO_TILES:-64}
spp=${DEMO_SPP:-64}
for tool in train infer; do
  [[ -x "$build/apps/$tool" ]] || { echo "demo: $build/apps/$tool is not built; run: bash scripts/setup.sh" >&2; exit 1; }
done
out=out/demo
mkdir -p "$out"
start=$(date +%s)
# Smaller than the quick preset (fewer images and tiles), scored on the whole test image.
common=(--shader shaders/mandelbrot.glsl --task denoise --preset quick --epochs "$epochs" --images 24 --tiles "$tiles"
        --spp "$spp" --test-spp "$spp" --test-window 0 --cache "$out/references")
for features in rgbx trace; do
  echo "demo: training the $features model ($epochs epochs, $tiles tiles of 64^2, references at $spp spp)"
  "$build/apps/train" "${common[@]}" --features "$features" --out "$out/$features" 2> "$out/$features.train.log" ||
    { tail -5 "$out/$features.train.log" >&2; exit 1; }
  grep -E "^epoch [0-9]+ done|finished" "$out/$features.train.log" | tail -2
done
echo "demo: denoising test view 'similar 0'"
"$build/apps/infer" --model "$out/rgbx" --test-set similar --index 0 -o "$out/rgbx.exr" --png "$out/rgbx.png" \
  --ref-cache "$out/test_references" --no-supersampling | sed 's/^/  RGBx: /'
"$build/apps/infer" --model "$out/trace" --test-set similar --index 0 -o "$out/ours.exr" --png "$out/ours.png" \
  --ref-cache "$out/test_references" --baseline "$out/rgbx.exr" --side-by-side "$out/mandelbrot_side_by_side.png" \
  --metrics-json "$out/metrics.json"
echo "demo: done in $(( $(date +%s) - start )) s; the picture is $out/mandelbrot_side_by_side.png"
