#!/usr/bin/env bash
# Quick start, command 1: install dependencies, build, start footfall-server on the embedded demo
# level (127.0.0.1:50051 unless --listen is given). Extra arguments go to the server.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build build -j2 --target footfall-server footfall-cli
exec build/bin/footfall-server "$@"
