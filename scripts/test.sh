#!/usr/bin/env bash
# Quick start, command 2: install dependencies, build, run the whole test suite.
#   scripts/test.sh [extra ctest args]      e.g. scripts/test.sh -L core
# Real-data tests read FOOTFALL_DATA_DIR (default ../shared/data); where it is absent they are
# skipped with a notice and the rest of the suite runs on generated geometry.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
data_dir="${FOOTFALL_DATA_DIR:-$(pwd)/../shared/data}"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFOOTFALL_DATA_DIR="$data_dir"
cmake --build build -j2
ctest --test-dir build --output-on-failure -j2 --timeout 600 "$@"
