#!/usr/bin/env bash
# The denoising experiment (paper §5.1, Tables 1 and 3) at a stated scale: for every shader
# and seed, train an `rgbx` and a `trace` ("ours") model on the same data, score both on the
# test set (similar, closer, farther) against references, with equal-time supersampling for
# ours, and update this preset's section of experiments/denoise/RESULTS.md in place.
#
#   experiments/denoise/run.sh --preset cpu [--shaders "mandelbrot mandelbulb"] [--seeds "1 2"]
#                              [--build build] [--threads N] [--features "rgbx trace"]
#                              [--score-only] [--variant NAME] [--task TASK] [--no-results] [--shared]
#                              [any further train overrides]
#
# --task TASK trains another task of apps/lib/learn/task.h into runs/<preset>-TASK/: simplified
# learns the full shader from its simplified variant's 1-spp trace (paper §5.2; add --gan 0.05
# and a --variant for the released conditional GAN), blur and sharpen the post-processed
# reference (§5.3). The references are the shader's, shared with the denoising runs of the
# preset; post-processing tasks score against the post-processed test references, and their
# equal-time supersampling is post-processed alike.
# --shared trains one network for all the --shaders (paper §6.3: per shader layers 1-4, layers
# 5-13 shared) into runs/<preset>-shared/; each shader's model is scored as any other.
# --variant NAME keeps an ablation apart: its runs go to runs/<preset>-NAME/ and its table
# to the section "<preset>-NAME" of RESULTS.md, e.g.
#   run.sh --preset quick --shaders mandelbrot --seeds "1 2" --variant no_rgbx_in_trace --ablate-rgbx-in-trace
#
# Small files, meant to be committed, so that an experiment longer than a session goes on in
# the next one: experiments/denoise/runs/<preset>/<shader>/<features>-s<seed>/ (config.json,
# tiles.json, whitening.txt, best.ckpt, log.csv, loss.png, tests/<image>.csv; last.ckpt until the
# model has finished) and
# runs/<preset>/<shader>/curves.png. Large files, regenerated from their keys when missing:
# out/denoise/<preset>/<shader>/ (references and test references, shared by the variants) and
# out/denoise/<preset>-<variant>/<shader>/ (denoised images, logs).
# A finished model is not trained again, an interrupted one resumes from its last epoch, and
# an image already scored is not scored again. --score-only also scores a model that has not
# finished (its best epoch so far); the tables mark it with its epochs, and its scores are
# taken again when it finishes.
set -euo pipefail
cd "$(dirname "$0")/../.."

preset=quick
shaders="bricks gear mandelbrot mandelbulb oceanic trippy_heart venice"
seeds=1
build=build
threads=0
feature_sets="rgbx trace"
score_only=0
variant=""
task=denoise
no_results=0
shared=0
extra=()
while (($#)); do
  case "$1" in
    --preset) preset=$2; shift 2 ;;
    --shaders) shaders=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --features) feature_sets=$2; shift 2 ;;
    --score-only) score_only=1; shift ;;  # score the models as they stand (best epoch so far), train nothing
    --variant) variant=$2; shift 2 ;;
    --no-results) no_results=1; shift ;;  # leave RESULTS.md alone (a study that tabulates its own)
    --shared) shared=1; shift ;;  # one network for all the --shaders (train --shared, paper 6.3)
    --task) task=$2; shift 2 ;;  # simplified | blur | sharpen | simplified_sharpen (apps/lib/learn/task.h)
    *) extra+=("$1"); shift ;;
  esac
done
for tool in train infer denoise_report; do
  [[ -x "$build/apps/$tool" ]] || { echo "run.sh: $build/apps/$tool is not built (bash scripts/setup.sh)" >&2; exit 1; }
done

label=$preset${variant:+-$variant}
task_option=""
[[ $task == denoise ]] || { label=$label-$task; task_option=" --task $task"; }
((!shared)) || { label=$label-shared; task_option+=" --shared"; }
runs="experiments/denoise/runs/$label"
scratch="out/denoise/$label"
# References are cached under keys of what they depend on, so every variant of a preset shares them.
references="out/denoise/$preset"
results=experiments/denoise/RESULTS.md

update_results() {
  ((!no_results)) || return 0
  local all="" section
  for d in "$runs"/*/; do [[ -d "$d" && $(basename "$d") != _* ]] && all+=" $(basename "$d")"; done
  section=$("$build/apps/denoise_report" --runs "$runs" --preset "$label" --shaders "$all" --include-unfinished)
  local begin="<!-- results:$label -->" end="<!-- /results:$label -->"
  [[ -f "$results" ]] || printf '# Denoising results\n' > "$results"
  if ! grep -qF "$begin" "$results"; then
    printf '\n## %s\n\n%s\n%s\n' "$label" "$begin" "$end" >> "$results"
  fi
  # Replace what stands between this preset's markers, leave the rest of the file alone.
  awk -v begin="$begin" -v end="$end" -v body="$section" -v cmd="experiments/denoise/run.sh --preset $preset${variant:+ --variant $variant}$task_option${extra[*]:+ ${extra[*]}}" \
      -v date="$(date -u +%Y-%m-%d)" '
    $0 == begin { print; print "Updated " date " by `" cmd "`."; print ""; print body; skip = 1; next }
    $0 == end { skip = 0 }
    !skip { print }' "$results" > "$results.tmp"
  mv "$results.tmp" "$results"
}

# The cpu preset as stated (1000-sample references, full test frames against 1000-sample
# references) fits the cheap shaders. The others render 18-55x slower than mandelbrot at
# 1 spp (experiments/gallery/table.md): on these 2 cores mandelbulb's 64-sample training
# references alone would take 4-6 hours and 256-sample references of the 30 full test frames
# far longer. They take a protocol scaled to sessions of this machine, both models of a
# shader alike so that the comparison stays fair: 16-sample training references (an L2 loss
# against unbiased noisy targets has the same minimiser), 12 epochs (2,400 steps, annealed by
# the same cosine schedule; on mandelbrot the ours/RGBx ratio of the validation loss stays
# within a few points of its final value from epoch 6 on, NOTES.md), and the 30 test frames
# scored on their centred 320x320 window against 64-sample references, so their figures
# include that reference's noise (it adds to both models' MSE alike and pulls the ratio
# towards 1).
preset_overrides() {  # shader
  [[ $preset == cpu ]] || return 0
  case $1 in
    bricks|gear|mandelbulb|oceanic|venice) echo "--spp 16 --epochs 12 --test-spp 64 --test-window 320" ;;
  esac
}

train_model() {  # shader features seed
  local model="$runs/$1/$2-s$3" log="$scratch/$1/$2-s$3.train.log"
  mkdir -p "$model" "$scratch/$1"
  echo "== $1: training $2 (seed $3), log $log" >&2
  # shellcheck disable=SC2046  # the overrides are words
  "$build/apps/train" --shader "shaders/$1.glsl" --task "$task" --features "$2" --preset "$preset" --seed "$3" \
    --out "$model" --cache "$references/$1/references" --threads "$threads" $(preset_overrides "$1") "${extra[@]}" 2> "$log" ||
    { echo "run.sh: training $1/$2-s$3 failed, see $log" >&2; tail -3 "$log" >&2; return 1; }
  tail -1 "$log" >&2
}

trained() {  # model directory: true when every planned epoch is in its log
  local dir=$1 planned done_epochs
  [[ -f "$dir/config.json" && -f "$dir/log.csv" ]] || return 1
  planned=$(grep -o '"epochs": [0-9]*' "$dir/config.json" | grep -o '[0-9]*$')
  done_epochs=$(($(grep -c . "$dir/log.csv") - 1))
  ((done_epochs >= planned))
}

score_model() {  # shader features seed
  local model="$runs/$1/$2-s$3" images="$scratch/$1/$2-s$3"
  mkdir -p "$model/tests" "$images"
  for group in similar closer farther; do
    local count
    count=$(grep -o "\"test_$group\": [0-9]*" "$model/config.json" | grep -o '[0-9]*$')
    # Equal-time supersampling is measured against ours (the trace model) only. Scores are of
    # the fp32 network on every machine: bf16 (infer's default where the CPU has it) moves
    # test FLIP by a few percent, as much as the differences the tables compare.
    local ss=(); [[ $2 == trace ]] || ss=(--no-supersampling)
    for ((i = 0; i < count; i++)); do
      [[ -s "$model/tests/$group$i.csv" ]] && continue
      echo "== $1: scoring $2-s$3 on $group $i" >&2
      "$build/apps/infer" --model "$model" --test-set "$group" --index "$i" -o "$images/$group$i.exr" \
        --png "$images/$group$i.png" --ref-cache "$references/$1/test_references" --threads "$threads" \
        --metrics-csv "$model/tests/$group$i.csv" --precision fp32 "${ss[@]}" > "$images/$group$i.txt"
    done
  done
}

# --shared: one train --shared run per features and seed into runs/<label>/_shared/, each
# shader's model linked where the loop below looks for it (and finds it trained).
if ((shared && !score_only)); then
  for seed in $seeds; do
    for features in $feature_sets; do
      group="$runs/_shared/$features-s$seed" paths=()
      for shader in $shaders; do paths+=("shaders/$shader.glsl"); done
      mkdir -p "$group" "$scratch"
      echo "== shared ${shaders// /+}: training $features (seed $seed), log $scratch/shared-$features-s$seed.train.log" >&2
      "$build/apps/train" --shared "${paths[@]}" --task "$task" --features "$features" --preset "$preset" --seed "$seed" \
        --out "$group" --cache "$references" --threads "$threads" "${extra[@]}" 2> "$scratch/shared-$features-s$seed.train.log" ||
        { echo "run.sh: the shared run failed, see $scratch/shared-$features-s$seed.train.log" >&2; exit 1; }
      rm -f "$group"/shared-*.ckpt  # needed only to go on; the models are finished
      for shader in $shaders; do
        mkdir -p "$runs/$shader"
        ln -sfn "../_shared/$features-s$seed/$shader" "$runs/$shader/$features-s$seed"
      done
    done
  done
fi

for shader in $shaders; do
  for seed in $seeds; do
    ok=1
    if ((!score_only)); then
      for features in $feature_sets; do
        model="$runs/$shader/$features-s$seed"
        was_trained=0; trained "$model" && was_trained=1
        train_model "$shader" "$features" "$seed" || ok=0
        # Scores of a model taken before it finished (--score-only: its best epoch so far) are
        # not its scores: a model that finishes now is scored again.
        if ((!was_trained)) && trained "$model"; then rm -f "$model"/tests/*.csv; fi
        # A finished model needs only best.ckpt; its last.ckpt (with the optimiser state) and a
        # GAN run's discriminator would triple what is committed.
        if trained "$model"; then rm -f "$model/last.ckpt" "$model"/discriminator-*.ckpt; fi
      done
    fi
    ((ok)) || continue
    for features in $feature_sets; do
      model="$runs/$shader/$features-s$seed"
      if trained "$model" || { ((score_only)) && [[ -f "$model/best.ckpt" ]]; }; then
        score_model "$shader" "$features" "$seed"
      fi
    done
    update_results
  done
done
update_results
((no_results)) || echo "run.sh: $results updated (section '$label')" >&2
