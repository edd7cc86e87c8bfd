#!/usr/bin/env bash
# Syntax and type check of dialect shaders with Khronos' glslangValidator (Debian package
# glslang-tools), independent of our own compiler: each file is wrapped as a GLSL ES 3.00
# fragment shader (Shadertoy uniforms declared, aux `out` globals given locations, a main()
# calling mainImage) and validated. Usage: shaders/check_glslang.sh [FILE.glsl...]
set -euo pipefail
cd "$(dirname "$0")/.."
command -v glslangValidator >/dev/null || { echo "check_glslang: glslangValidator not installed (apt-get install glslang-tools)" >&2; exit 2; }
files=("$@")
((${#files[@]})) || files=(shaders/*.glsl)
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
status=0
for f in "${files[@]}"; do
  wrapped="$tmp/$(basename "$f" .glsl).frag"
  {
    printf '#version 300 es\nprecision highp float;\nprecision highp int;\n'
    printf 'uniform vec3 iResolution; uniform float iTime; uniform float iTimeDelta; uniform int iFrame;\n'
    printf 'uniform vec4 iMouse; uniform vec3 iChannelResolution[4];\n'
    printf 'uniform highp sampler2D iChannel0, iChannel1, iChannel2, iChannel3;\n'
    printf 'layout(location = 0) out vec4 st_fragColor;\n'
    printf '#line 1\n'
    # Aux outputs need explicit locations in GLSL ES when there are several.
    awk 'BEGIN { n = 1 } /^out / { sub(/^out /, "layout(location = " n++ ") out "); } { print }' "$f"
    printf '\nvoid main() { mainImage(st_fragColor, gl_FragCoord.xy); }\n'
  } >"$wrapped"
  if out=$(glslangValidator -S frag "$wrapped" 2>&1); then
    echo "ok    $f"
  else
    echo "FAIL  $f"; echo "$out" | grep -v '^$' | sed "s|$wrapped|$f|g" | head -20
    status=1
  fi
done
exit $status
