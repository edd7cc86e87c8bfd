#!/usr/bin/env bash
# The temporal experiment (paper Appendix F, Table 2): for each shader and seed, train a
# temporal model of ours (the trace) and of RGBx on sequences of 8 frames 1/30 s apart
# (train --temporal-frames 8, with the temporal PatchGAN), then run 30-frame sequences from
# every test view with them and with the per-frame models of the same protocol
# (experiments/denoise/runs/<preset>-base, trained by experiments/denoise/ablations.sh), and
# write experiments/temporal/RESULTS.md: the last frame's errors (the paper's measure) and
# how much consecutive outputs differ (the steadiness a temporal model is for).
#
#   experiments/temporal/run.sh [--preset quick] [--task denoise|simplified] [--shaders "mandelbrot"]
#                               [--seeds "1 2"] [--features "trace rgbx"] [--no-gan]
#                               [--identity-init] [--tiles N] [--build build] [--threads N]
#
# Ablations, each in a results section of its own beside the per-frame sequences already
# scored: --no-gan without the temporal PatchGAN ("<preset>-no_gan"), --identity-init with
# layers 2-4 started as a per-frame model's instead of Xavier ("<preset>-identity_init"),
# --tiles N with N training sequences instead of 64 ("<preset>-tiles_N"; --epochs scales so
# that the steps stay near 640).
# --task simplified: the input is the simplified shader's (paper Table 2, "simp" rows), the
# per-frame models those of experiments/denoise/runs/<preset>-simplified, and the results go
# to the section of that task.
#
# Committed, small: runs/<preset>/<shader>/<features>-s<seed>/ (config.json, tiles.json,
# whitening.txt, best.ckpt, log.csv, loss.png; last.ckpt and the discriminator while a model
# is unfinished) and runs/<preset>/<shader>/sequences/<model>/<view>.json (infer's metrics).
# References (out/temporal/references/<shader>/, shared by every preset, task and ablation:
# their file names are their keys) and images go to out/temporal/ and are regenerated. A finished
# model is not trained again, a scored sequence not scored again.
set -euo pipefail
cd "$(dirname "$0")/../.."

preset=quick task=denoise shaders=mandelbrot seeds=1 build=build threads=0 frames=30 gan=0.05 init=xavier tiles=64 features_list="trace rgbx"
while (($#)); do
  case $1 in
    --preset) preset=$2; shift 2 ;;
    --task) task=$2; shift 2 ;;
    --features) features_list=$2; shift 2 ;;
    --no-gan) gan=0; shift ;;
    --identity-init) init=identity; shift ;;
    --tiles) tiles=$2; shift 2 ;;
    --shaders) shaders=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    *) echo "run.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
for tool in train infer denoise_report; do
  [[ -x "$build/apps/$tool" ]] || { echo "run.sh: $build/apps/$tool is not built (bash scripts/setup.sh)" >&2; exit 1; }
done
# The per-frame models' protocol made temporal: as many steps (sequences of one tile, one per
# step) and the paper's GAN weight. denoise: experiments/denoise/ablations.sh's "base";
# simplified: experiments/denoise/run.sh --task simplified.
case $task in
  denoise) per_frame=experiments/denoise/runs/$preset-base label=$preset
           protocol=(--preset "$preset" --trace shader --lr-schedule cosine --warmup 30) ;;
  simplified) per_frame=experiments/denoise/runs/$preset-simplified label=$preset-simplified
              protocol=(--preset "$preset" --task simplified) ;;
  *) echo "run.sh: --task is denoise or simplified" >&2; exit 2 ;;
esac
protocol+=(--temporal-frames 8 --tiles "$tiles" --gan "$gan" --temporal-init "$init")
((tiles == 64)) || protocol+=(--epochs $(((640 + tiles - 1) / tiles)))
# An ablation's per-frame sequences are those already scored for the released protocol.
scored_elsewhere=""
if [[ $gan == 0 || $init != xavier || $tiles != 64 ]]; then scored_elsewhere=experiments/temporal/runs/$label; fi
if [[ $gan == 0 ]]; then label+=-no_gan; fi
if [[ $init != xavier ]]; then label+=-${init}_init; fi
if [[ $tiles != 64 ]]; then label+=-tiles_$tiles; fi
runs=experiments/temporal/runs/$label
logs=out/temporal/$label

finished() {  # model directory
  [[ -f "$1/config.json" && -f "$1/log.csv" ]] || return 1
  local planned done_epochs
  planned=$(grep -o '"epochs": [0-9]*' "$1/config.json" | head -1 | grep -o '[0-9]*$')
  done_epochs=$(($(grep -c . "$1/log.csv") - 1))
  ((done_epochs >= planned))
}

test_count() {  # model directory, group
  grep -o "\"test_$2\": [0-9]*" "$1/config.json" | head -1 | grep -o '[0-9]*$'
}

# Scores `model` on a sequence from every test view into DIR/<group><i>.json.
score() {  # model, metrics directory, log name
  local model=$1 dir=$2 name=$3 group i
  mkdir -p "$dir" "$logs/images"
  for group in similar closer farther; do
    for ((i = 0; i < $(test_count "$model" "$group"); ++i)); do
      [[ -f "$dir/$group$i.json" ]] && continue
      "$build/apps/infer" --model "$model" --test-set "$group" --index "$i" --frames "$frames" --threads "$threads" \
        --no-supersampling --ref-cache "out/temporal/references/$shader" --metrics-json "$dir/$group$i.json" \
        -o "$logs/images/$shader-$name-$group$i.exr" >> "$logs/$shader-$name.score.log" 2>&1 ||
        { echo "run.sh: scoring $model failed, see $logs/$shader-$name.score.log" >&2; tail -3 "$logs/$shader-$name.score.log" >&2; exit 1; }
    done
  done
}

sections=()
for shader in $shaders; do
  for seed in $seeds; do
    for features in $features_list; do
      model=$runs/$shader/$features-s$seed
      mkdir -p "$logs"
      if ! finished "$model"; then
        echo "== $shader: training temporal $features (seed $seed), log $logs/$shader-$features-s$seed.log" >&2
        "$build/apps/train" --shader "shaders/$shader.glsl" --features "$features" --seed "$seed" "${protocol[@]}" \
          --threads "$threads" --cache "out/temporal/references/$shader" --out "$model" 2> "$logs/$shader-$features-s$seed.log" ||
          { echo "run.sh: training $model failed, see $logs/$shader-$features-s$seed.log" >&2; tail -3 "$logs/$shader-$features-s$seed.log" >&2; exit 1; }
        tail -1 "$logs/$shader-$features-s$seed.log" >&2
      fi
      rm -f "$model"/last.ckpt "$model"/*discriminator-*.ckpt  # finished: best.ckpt is what is scored
      echo "== $shader: sequences of temporal $features (seed $seed)" >&2
      score "$model" "$runs/$shader/sequences/temporal-$features-s$seed" "temporal-$features-s$seed"
      copied=$scored_elsewhere/$shader/sequences/per-frame-$features-s$seed
      if [[ -n $scored_elsewhere && -d $copied ]]; then
        mkdir -p "$runs/$shader/sequences" && cp -r "$copied" "$runs/$shader/sequences/"
      elif [[ -f "$per_frame/$shader/$features-s$seed/best.ckpt" ]]; then
        echo "== $shader: sequences of per-frame $features (seed $seed)" >&2
        score "$per_frame/$shader/$features-s$seed" "$runs/$shader/sequences/per-frame-$features-s$seed" \
          "per-frame-$features-s$seed"
      fi
    done
  done
done

# Every shader of this preset and task scored so far, this run's and earlier ones'.
for dir in "$runs"/*/sequences; do
  [[ -d $dir ]] || continue
  shader=$(basename "$(dirname "$dir")")
  models=() ratios=()
  for seed in $(ls "$dir" | sed -n 's/.*-s\([0-9]*\)$/\1/p' | sort -un); do
    for kind in temporal per-frame; do
      for features in trace rgbx; do
        if [[ -d "$dir/$kind-$features-s$seed" ]]; then models+=("$kind-$features-s$seed=$dir/$kind-$features-s$seed"); fi
      done
      if [[ -d "$dir/$kind-trace-s$seed" && -d "$dir/$kind-rgbx-s$seed" ]]; then
        ratios+=(--ratio "$kind-trace-s$seed/$kind-rgbx-s$seed")
      fi
    done
    for features in trace rgbx; do
      if [[ -d "$dir/temporal-$features-s$seed" && -d "$dir/per-frame-$features-s$seed" ]]; then
        ratios+=(--ratio "temporal-$features-s$seed/per-frame-$features-s$seed")
      fi
    done
  done
  sections+=("### $shader" "" "$("$build/apps/denoise_report" --sequences "${models[@]}" "${ratios[@]}")" "")
  # The last frame of the first similar view's sequence, each model side by side (seed 1).
  pictures=() names=()
  for m in temporal-trace-s1 temporal-rgbx-s1 per-frame-trace-s1 per-frame-rgbx-s1; do
    f=$(printf '%s/images/%s-%s-similar0_%03d.exr' "$logs" "$shader" "$m" $((frames - 1)))
    if [[ -f $f ]]; then pictures+=("$f"); names+=("$m"); fi
  done
  if ((${#pictures[@]})) && command -v oiiotool > /dev/null; then
    oiiotool "${pictures[@]}" --mosaic "${#pictures[@]}x1" -o "$dir/../last_frames.png"
    sections+=("Frame $frames of the first similar view's sequence, left to right: ${names[*]}:" ""
               "![last frames](runs/$label/$shader/last_frames.png)" "")
  elif [[ -f $dir/../last_frames.png ]]; then  # committed by an earlier run, whose images are gone
    sections+=("Frame $frames of the first similar view's sequence, the seed-1 models side by side (an earlier run's picture):" ""
               "![last frames](runs/$label/$shader/last_frames.png)" "")
  fi
done

# This run's section of RESULTS.md (one per preset and task), the others kept as they are.
results=experiments/temporal/RESULTS.md
body=$(printf '%s\n' "${sections[@]}")
begin="<!-- results:$label -->" end="<!-- /results:$label -->"
[[ -f $results ]] || {
  echo "# Temporal results"
  echo
  echo "Paper Appendix F and Table 2: a temporal model generates each frame of a sequence from its"
  echo "own 1-spp input and the two frames before it (their 1-spp colour and its own outputs), and"
  echo "is trained on sequences of 8 frames 1/30 s apart with a temporal PatchGAN on 3-frame"
  echo "chunks. The test runs a 30-frame sequence from every test view; a temporal model is given"
  echo "the references of the first two frames. \"temporal-*\" are such models, \"per-frame-*\" the"
  echo "per-frame models of the same protocol on the same sequences. Errors are of the last frame,"
  echo "means over the sequences, on 8-bit images. \"Last two outputs\" is how much frames 29 and 30"
  echo "of a model's output differ (the paper's adjacent-frame measure, with MSE and ꟻLIP for its"
  echo "LPIPS), and the last column the mean over consecutive generated frames next to the"
  echo "references' own (the scene's motion). How to read these figures and what they do not show:"
  echo "[NOTES.md](NOTES.md)."
  echo
} > "$results"
section=$(printf '%s\n%s\n\n%s\n%s\n%s' "$begin" \
  "Every shader scored so far at this preset and task; last updated by \`experiments/temporal/run.sh --preset $preset --task $task --shaders \"$shaders\" --seeds \"$seeds\"\` on $(date -u +%Y-%m-%d). The models: \`train ${protocol[*]}\`." \
  "$body" "$end" "")
if grep -qF "$begin" "$results"; then
  awk -v begin="$begin" -v end="$end" -v section="$section" '
    $0 == begin { print section; skip = 1; next }
    $0 == end { skip = 0; next }
    !skip { print }' "$results" > "$results.tmp" && mv "$results.tmp" "$results"
else
  printf '## %s\n\n%s\n' "$label" "$section" >> "$results"
fi
echo "run.sh: $results updated (section '$label')" >&2
