#!/usr/bin/env bash
# Quick start, command 2: install dependencies, build, run the whole test suite.
#   scripts/test.sh [extra ctest args]      e.g. scripts/test.sh -L core
# Real-data tests read FOOTFALL_DATA_DIR (default ../shared/data); where it is absent they are
# skipped with a notice and the rest of the suite runs on generated geometry.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
data_dir="${FOOTFALL_DATA_DIR:-$(pwd)/../shared/data}"
# The fuzz label first (the libFuzzer targets in a clang build of their own, ASan + UBSan, 20 s
# each; scripts/fuzz.sh runs them for hours). FOOTFALL_SKIP_FUZZ=1 leaves it out.
if [[ "${FOOTFALL_SKIP_FUZZ:-0}" != 1 ]]; then
  CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DFOOTFALL_FUZZ=ON \
    -DFOOTFALL_BUILD_TESTS=OFF -DFOOTFALL_BUILD_TOOLS=OFF -DFOOTFALL_DATA_DIR="$data_dir"
  cmake --build build-fuzz -j2 --target footfall-fuzz-obj footfall-fuzz-gltf \
    footfall-fuzz-upload footfall-fuzz-pose_frame
  ctest --test-dir build-fuzz -L fuzz --output-on-failure --timeout 600
fi
# Then the whole suite.
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFOOTFALL_DATA_DIR="$data_dir"
cmake --build build -j2
ctest --test-dir build --output-on-failure -j2 --timeout 600 "$@"
