# Sourced by experiments/boids/run.sh and experiments/fluid/run.sh: the options they share,
# then for each seed ours (trace) and the I/O baseline (io) trained on the same data, each
# finished model left with best.ckpt only, and all of them scored together by `infer --report`.
#
#   simulation_runs TASK "$@"   (TASK: boids or fluid; options --preset --seeds --build --threads)
#
# Sets preset, seeds, runs (experiments/TASK/runs/PRESET) and report (experiments/TASK/report/PRESET).
simulation_runs() {
  local task=$1
  shift
  preset=cpu seeds=1
  local build=build threads=0
  while (($#)); do
    case $1 in
      --preset) preset=$2; shift 2 ;;
      --seeds) seeds=$2; shift 2 ;;
      --build) build=$2; shift 2 ;;
      --threads) threads=$2; shift 2 ;;
      *) echo "run.sh: unknown option $1" >&2; exit 2 ;;
    esac
  done
  local tool
  for tool in train infer; do
    [[ -x "$build/apps/$tool" ]] || { echo "run.sh: $build/apps/$tool is not built (bash scripts/setup.sh)" >&2; exit 1; }
  done
  runs=experiments/$task/runs/$preset
  report=experiments/$task/report/$preset
  local logs=out/$task/$preset
  mkdir -p "$runs" "$logs"

  local models=() seed features model planned done_epochs
  for seed in $seeds; do
    for features in trace io; do
      model=$runs/$features-s$seed
      models+=("$model")
      if [[ -f "$model/config.json" && -f "$model/log.csv" ]]; then
        planned=$(grep -o '"epochs": [0-9]*' "$model/config.json" | grep -o '[0-9]*$')
        done_epochs=$(($(grep -c . "$model/log.csv") - 1))
        if ((done_epochs >= planned)); then
          rm -f "$model/last.ckpt"
          continue
        fi
      fi
      echo "== $task: training $features (seed $seed), log $logs/$features-s$seed.log" >&2
      "$build/apps/train" --task "$task" --features "$features" --preset "$preset" --seed "$seed" --out "$model" \
        --threads "$threads" 2> "$logs/$features-s$seed.log" ||
        { echo "run.sh: training $model failed, see $logs/$features-s$seed.log" >&2; tail -3 "$logs/$features-s$seed.log" >&2; exit 1; }
      tail -1 "$logs/$features-s$seed.log" >&2
      rm -f "$model/last.ckpt"  # finished: best.ckpt is what is scored, and the log says it is done
    done
  done

  echo "== $task: scoring ${models[*]}" >&2
  local compare=() m
  for m in "${models[@]:1}"; do compare+=(--compare "$m"); done
  "$build/apps/infer" --model "${models[0]}" "${compare[@]}" --report "$report" --threads "$threads" \
    > "$logs/report.md" 2> "$logs/report.log"
}
