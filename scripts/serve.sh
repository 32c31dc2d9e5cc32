#!/usr/bin/env bash
# Quick start, command 1: install dependencies, build, start footfall-server on the embedded demo
# level (127.0.0.1:50051 unless --listen is given; extra arguments go to the server), then run
# footfall-demo beside it for a few seconds (a crowd walking the demo level through the client
# library) to show it working. The server keeps running until Ctrl-C.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build build -j2 --target footfall-server footfall-cli footfall-demo
build/bin/footfall-server "$@" &
server=$!
trap 'kill -TERM "$server" 2>/dev/null; wait "$server"' INT TERM
sleep 1
build/bin/footfall-demo --server "${FOOTFALL_DEMO_SERVER:-127.0.0.1:50051}" --characters 10 \
    --seconds 5 || true
echo "footfall-server is running (pid $server); Ctrl-C stops it"
wait "$server"
