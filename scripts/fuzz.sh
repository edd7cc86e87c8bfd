#!/usr/bin/env bash
# Builds the libFuzzer harnesses (fuzz/) in build-fuzz/, makes their seed corpora, replays
# fuzz/regressions/, then fuzzes each harness and prints, per harness, the executions done
# and the crashes found. Installs nothing: it says which packages are missing.
#
#   scripts/fuzz.sh                     CI-sized: every harness for 30 s (a few minutes)
#   scripts/fuzz.sh --seconds 3600      longer: an hour per harness
#   scripts/fuzz.sh --bar               the issue's bar: 10^6 runs of frontend, 10^5 of each reader
#   scripts/fuzz.sh --runs 100000 --only exr,texture
# Options: --seconds S | --runs N (per harness), --only a,b (harness names without _fuzzer),
#   --keep-going (fork mode: carry on after a crash, hang or OOM and collect them all),
#   --jobs J (build parallelism, default 2). Exit status 1 when anything crashed.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
build=$root/build-fuzz
seconds=30
runs=""
bar=0
only=""
keep_going=0
jobs=2
harnesses=(frontend settings checkpoint whitening exr texture)

usage() { sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
while [[ $# -gt 0 ]]; do
  case $1 in
    --seconds) seconds=$2; runs=""; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    --bar) bar=1; shift ;;
    --only) only=$2; shift 2 ;;
    --keep-going) keep_going=1; shift ;;
    --jobs) jobs=$2; shift 2 ;;
    -h|--help) usage ;;
    *) echo "fuzz.sh: unknown option '$1'" >&2; usage ;;
  esac
done
if [[ -n $only ]]; then IFS=, read -r -a harnesses <<< "$only"; fi

# --- toolchain -------------------------------------------------------------------------
missing=()
command -v clang-14 > /dev/null || missing+=(clang-14)
command -v clang++-14 > /dev/null || missing+=(clang-14)
if command -v clang-14 > /dev/null &&
   [[ ! -f $(clang-14 -print-file-name=libclang_rt.fuzzer-x86_64.a) &&
      ! -f $(clang-14 -print-runtime-dir)/libclang_rt.fuzzer-x86_64.a ]]; then
  missing+=(libclang-rt-14-dev)
fi
if [[ ${#missing[@]} -gt 0 ]]; then
  echo "fuzz.sh: missing $(printf '%s\n' "${missing[@]}" | sort -u | tr '\n' ' ')" >&2
  echo "  install with: apt-get install -y clang-14 libclang-rt-14-dev" >&2
  exit 1
fi

# --- build -----------------------------------------------------------------------------
if [[ ! -f $build/CMakeCache.txt ]]; then
  CC=clang-14 CXX=clang++-14 cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DSHADETRACE_FUZZ=ON -DBUILD_TESTING=OFF
fi
targets=(fuzz_make_seeds)
for h in "${harnesses[@]}"; do targets+=("${h}_fuzzer"); done
ninja -C "$build" -j "$jobs" "${targets[@]}"

# --- seed corpora ----------------------------------------------------------------------
# Regenerated every run from the repository and the project's writers; nothing is committed.
seeds=$build/fuzz/seeds
rm -rf "$seeds"
"$build/fuzz/fuzz_make_seeds" "$seeds"
mkdir -p "$seeds"/{frontend,settings,checkpoint,whitening,exr,texture}
cp "$root"/shaders/*.glsl "$root"/shaders/conformance/*.glsl "$root"/tests/compiler/golden/*.glsl \
   "$root"/tests/runtime/data/*.glsl "$root"/tests/apps/data/*.glsl "$seeds/frontend/"
cp "$root"/shaders/*.json "$root"/tests/apps/data/*.json "$seeds/settings/"
# Harnesses with a switch byte get the file behind each switch value they read (README).
prefixed() {  # prefixed HARNESS FILE SWITCH...
  local h=$1 f=$2; shift 2
  local name
  name=$(echo "${f#"$root"/}" | tr '/' '_')
  for s in "$@"; do { printf "\\x$(printf %02x "$s")"; cat "$f"; } > "$seeds/$h/$name-$s"; done
}
while IFS= read -r f; do prefixed texture "$f" 0 1 3; done \
  < <(find "$root/shaders/textures" "$root/tests" -name '*.png' -size -64k)
while IFS= read -r f; do cp "$f" "$seeds/exr/"; done < <(find "$root/tests" -name '*.exr' -size -64k)
while IFS= read -r f; do prefixed checkpoint "$f" 0 1; done \
  < <(find "$root/experiments" "$root/tests" -name '*.ckpt' -size -64k 2> /dev/null)
while IFS= read -r f; do prefixed whitening "$f" 0 1; done \
  < <(find "$root/experiments" -name 'whitening*.txt' -size -64k 2> /dev/null | head -n 8)

# --- regressions, then fuzzing -----------------------------------------------------------
# OpenImageIO 2.4 keeps the error text of each failed read (ImageInput::geterror) for good:
# a leak in the library, not ours, that would stop every texture run at once (per input with
# libFuzzer's -detect_leaks, and at exit with LeakSanitizer's own detect_leaks).
declare -A extra=([texture]=-detect_leaks=0)
declare -A asan_extra=([texture]=:detect_leaks=0)
declare -A max_len=([frontend]=4096 [settings]=8192 [checkpoint]=16384 [whitening]=8192 [exr]=16384 [texture]=65536)
export ASAN_OPTIONS=${ASAN_OPTIONS:-allocator_may_return_null=1:detect_stack_use_after_return=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1}
status=0
summary=()
for h in "${harnesses[@]}"; do
  bin=$build/fuzz/${h}_fuzzer
  [[ -x $bin ]] || { echo "fuzz.sh: no harness '$h' (have: frontend settings checkpoint whitening exr texture)" >&2; exit 2; }
  logs=$build/fuzz/logs
  art=$build/fuzz/artifacts/$h
  corpus=$build/fuzz/corpus/$h
  mkdir -p "$logs" "$corpus"
  rm -rf "$art" && mkdir -p "$art"

  regressions=$root/fuzz/regressions/$h
  reg_note="no regressions"
  if compgen -G "$regressions/*" > /dev/null; then
    if ASAN_OPTIONS="$ASAN_OPTIONS${asan_extra[$h]:-}" "$bin" ${extra[$h]:-} -timeout=2 -rss_limit_mb=2048 "$regressions"/* > "$logs/$h-regressions.log" 2>&1; then
      reg_note="regressions pass"
    else
      reg_note="REGRESSION FAILS (see $logs/$h-regressions.log)"
      status=1
    fi
  fi

  limit=(-max_total_time="$seconds")
  if [[ $bar -eq 1 ]]; then
    if [[ $h == frontend ]]; then limit=(-runs=1000000); else limit=(-runs=100000); fi
  elif [[ -n $runs ]]; then
    limit=(-runs="$runs")
  fi
  mode=()
  [[ $keep_going -eq 1 ]] && mode=(-fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1)
  echo "== $h: ${limit[*]} ${mode[*]}"
  start=$(date +%s)
  set +e
  ASAN_OPTIONS="$ASAN_OPTIONS${asan_extra[$h]:-}" \
  "$bin" "${mode[@]}" "${limit[@]}" ${extra[$h]:-} -timeout=2 -rss_limit_mb=2048 -max_len="${max_len[$h]}" \
    -print_final_stats=1 -artifact_prefix="$art/" "$corpus" "$seeds/$h" > "$logs/$h.log" 2>&1
  set -e
  elapsed=$(( $(date +%s) - start ))
  execs=$(grep -o 'stat::number_of_executed_units: [0-9]*' "$logs/$h.log" | tail -n 1 | grep -o '[0-9]*$' || true)
  [[ -n $execs ]] || execs=$(grep -o '^#[0-9]*' "$logs/$h.log" | tail -n 1 | tr -d '#' || true)
  found=$(find "$art" -type f | sort)
  if [[ -n $found ]]; then
    status=1
    summary+=("$h: ${execs:-?} executions in ${elapsed} s, $reg_note, crashes: $(echo "$found" | tr '\n' ' ')")
  else
    summary+=("$h: ${execs:-?} executions in ${elapsed} s, $reg_note, crashes: 0")
  fi
done

echo
echo "== fuzz summary (logs in $build/fuzz/logs)"
printf '%s\n' "${summary[@]}"
exit $status
