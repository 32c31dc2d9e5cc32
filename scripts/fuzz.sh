#!/usr/bin/env bash
# Fuzzes every libFuzzer target for SECONDS each (default 1800), one after another, in a clang
# build dir of its own (build-fuzz; FOOTFALL_FUZZ=ON: ASan + UBSan + libFuzzer).
#   scripts/fuzz.sh [SECONDS]          all targets
#   FUZZ_TARGETS="obj gltf" scripts/fuzz.sh 600
#   FUZZ_JOBS=2 scripts/fuzz.sh 3600   that many fuzzer processes per target (libFuzzer -fork)
# The corpus each run grows is build-fuzz/tests/fuzz/corpus/<target>/ (kept between runs); the
# committed seeds in tests/fuzz/corpus/<target>/ are read, never written. A crash, leak or timeout
# stops that target's run and is saved as build-fuzz/tests/fuzz/artifacts/<target>/crash-<sha1>
# (or leak-, timeout-, oom-); the script then goes on with the next target and exits 1 at the end.
# Reproduce one: build-fuzz/bin/footfall-fuzz-<target> build-fuzz/tests/fuzz/artifacts/<target>/crash-...
#   FUZZ_CPU=1 scripts/fuzz.sh 1800    SECONDS of CPU (user + system) instead of wall time: the
#                                      fuzzer is interrupted (SIGINT, final stats kept) when it has
#                                      used them; for runs under `nice -n 19` on a shared machine
#   FUZZ_CORPUS_DIR=/work/fuzz-corpus  grow the corpus in DIR/<target>/ instead (outside the build
#                                      dir: survives its removal)
# Each target's line "fuzz.sh: <target> used N CPU s" says what it got.
set -euo pipefail

seconds="${1:-1800}"
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${FUZZ_BUILD_DIR:-$root/build-fuzz}"
read -r -a targets <<<"${FUZZ_TARGETS:-obj gltf upload pose_frame}"
jobs="${FUZZ_JOBS:-1}"
data_dir="${FOOTFALL_DATA_DIR:-$root/../shared/data}"
corpus_root="${FUZZ_CORPUS_DIR:-$build/tests/fuzz/corpus}"
cpu_budget="${FUZZ_CPU:-0}"
ticks="$(getconf CLK_TCK)"
if [[ "$cpu_budget" == 1 ]] && ((jobs > 1)); then
  echo "fuzz.sh: FUZZ_CPU=1 counts one fuzzer process: leave FUZZ_JOBS at 1" >&2
  exit 2
fi

# CPU seconds (user + system, all threads) process $1 has used, or nothing once it is gone.
cpu_seconds() {
  local stat fields
  stat="$(cat "/proc/$1/stat" 2>/dev/null)" || return 0
  read -r -a fields <<<"${stat##*) }"  # fields from the 3rd (state) on: utime is the 14th
  echo $(((fields[11] + fields[12]) / ticks))
}

CC=clang CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DFOOTFALL_FUZZ=ON \
  -DFOOTFALL_BUILD_TESTS=OFF -DFOOTFALL_BUILD_TOOLS=OFF -DFOOTFALL_DATA_DIR="$data_dir" >/dev/null
cmake --build "$build" -j "${FUZZ_BUILD_JOBS:-2}" --target "${targets[@]/#/footfall-fuzz-}"

failed=()
for t in "${targets[@]}"; do
  corpora=("$corpus_root/$t" "$root/tests/fuzz/corpus/$t")
  if [[ -d "$build/tests/fuzz/data_seeds/$t" ]]; then corpora+=("$build/tests/fuzz/data_seeds/$t"); fi
  artifacts="$build/tests/fuzz/artifacts/$t"
  mkdir -p "${corpora[0]}" "$artifacts"
  fork=()
  if ((jobs > 1)); then fork=(-fork="$jobs" -ignore_crashes=1); fi
  echo "fuzz.sh: $t for ${seconds}s (log: $artifacts/fuzz.log)"
  stamp="$(mktemp)"
  rc=0
  wall="$seconds"
  if [[ "$cpu_budget" == 1 ]]; then wall=0; fi  # no wall limit: the CPU watch below ends it
  "$build/bin/footfall-fuzz-$t" -max_total_time="$wall" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$artifacts/" "${fork[@]}" "${corpora[@]}" \
    >"$artifacts/fuzz.log" 2>&1 &
  pid=$!
  used=0
  interrupted=0
  while kill -0 "$pid" 2>/dev/null; do
    now="$(cpu_seconds "$pid")"
    if [[ -n "$now" ]]; then used="$now"; fi
    if [[ "$cpu_budget" == 1 ]] && ((used >= seconds)); then
      kill -INT "$pid"
      interrupted=1
      break
    fi
    sleep 5
  done
  wait "$pid" || rc=$?
  # libFuzzer 14 exits 72 when interrupted (after its final stats): the budget's end, not a crash.
  if ((interrupted == 1 && rc == 72)); then rc=0; fi
  echo "fuzz.sh: $t used ${used} CPU s"
  found="$(find "$artifacts" -maxdepth 1 -type f ! -name fuzz.log -newer "$stamp" -printf '  %f\n')"
  rm -f "$stamp"
  if ((rc != 0)) || [[ -n "$found" ]]; then
    failed+=("$t")
    echo "fuzz.sh: $t FOUND A CRASH (exit $rc), in $artifacts/:"
    echo "$found"
  fi
  grep -E '^#[0-9]+.*DONE|^stat::(average_exec_per_sec|peak_rss_mb)' "$artifacts/fuzz.log" || true
done
if ((${#failed[@]} > 0)); then
  echo "fuzz.sh: crashes in: ${failed[*]}"
  exit 1
fi
echo "fuzz.sh: no crash in ${targets[*]}"
