#!/usr/bin/env bash
# Regenerates the shader-suite gallery: experiments/gallery/contact_sheet.png (one row per
# shader: 1 spp | reference | aux features | simplified 1 spp) and, with --table, the
# measurement table in experiments/gallery/table.md (pasted into its README).
#   experiments/gallery.sh [--ref-spp N] [--table] [--shaders a,b,...] [--build DIR]
# --ref-spp defaults to 1000, as the paper's references; prints the time of each reference.
set -euo pipefail
cd "$(dirname "$0")/.."
ref_spp=1000; table=0; shaders=""; build=build
while (($#)); do
  case "$1" in
    --ref-spp) ref_spp="$2"; shift 2 ;;
    --table) table=1; shift ;;
    --shaders) shaders="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    *) echo "gallery.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
done
[ -x "$build/apps/gallery" ] || cmake --build "$build" --target gallery
args=(); [ -n "$shaders" ] && args+=(--shaders "$shaders")
"$build/apps/gallery" sheet --ref-spp "$ref_spp" --out experiments/gallery/contact_sheet.png "${args[@]}"
if ((table)); then
  tmp=$(mktemp)
  "$build/apps/gallery" table "${args[@]}" > "$tmp"
  mv "$tmp" experiments/gallery/table.md
  cat experiments/gallery/table.md
fi
