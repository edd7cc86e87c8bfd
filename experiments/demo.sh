#!/usr/bin/env bash
# The main job on a bundled shader (grows into the quick denoising demo).
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p out
./build/apps/shadec check shaders/conformance/*.glsl
