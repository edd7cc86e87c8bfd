#!/usr/bin/env bash
# Installs the Debian 12 packages shadetrace needs (when missing) and builds it in build/.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  cmake ninja-build g++ pkg-config
  libgtest-dev libgmock-dev            # tests
  libtbb-dev libembree-dev libglm-dev  # runtime: tasks, ray tracing, vector math
  libopenexr-dev libopenimageio-dev openimageio-tools zlib1g-dev libpng-dev  # image I/O (+ oiiotool for checks; zlib: PNG CRCs; libpng: the oracle's previews)
  libeigen3-dev libcli11-dev nlohmann-json3-dev        # GEMM, command lines, settings files
  libceres-dev                         # shadec simplify: robust fits of surrogate expressions
  libosmesa6-dev libgl1-mesa-dri libegl-dev libgles-dev  # Mesa llvmpipe/softpipe: conformance oracle
  glslang-tools                        # shaders/check_glslang.sh: Khronos validator for the suite
  libopenmpi-dev openmpi-bin           # train over MPI (optional: the build works without it)
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}" >&2
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
