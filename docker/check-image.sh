#!/usr/bin/env bash
# Builds docker/Dockerfile from a clean clone and checks that its runtime stage serves, on a
# machine without a Docker engine and where containers cannot be started (as here: setrlimit is
# refused), with Debian's own tools:
#   1. a debian:12 base image: `debootstrap --variant=minbase bookworm`, `podman import` (tagged
#      debian:12 and debian:12-slim, the Dockerfile's two bases);
#   2. a clean `git clone` of this repository's HEAD (only what is committed: no build/ dir);
#   3. `podman build --isolation chroot --network host` of the Dockerfile (its build stage runs
#      scripts/install-deps.sh, the build and the test suite);
#   4. the runtime stage's filesystem exported (`podman create` + `podman export`, never started);
#   5. the image's ENTRYPOINT run under `chroot` as the image's USER, on 127.0.0.1 and a free port
#      instead of 0.0.0.0:50051; then, from inside the same root, the image's HEALTHCHECK command
#      (footfall-cli health) and a Correct call on the demo level (footfall-cli correct), whose
#      answer must place the foot on the demo level's floor.
# Exit status: 0 when all of that holds, 1 when a check fails, 2 when a tool is missing.
#   sudo bash docker/check-image.sh            (root: debootstrap, podman and chroot need it)
#   CHECK_IMAGE_WORK=/var/tmp/ffimg bash docker/check-image.sh
#   KEEP_BASE=1 ...   reuse the base image of an earlier run (debootstrap takes minutes)
# Needs: sudo bash scripts/install-deps.sh --image (podman, debootstrap). Slow: the build stage
# compiles and tests the whole project (20 to 40 minutes on 2 cores); run it under `nice`.
set -euo pipefail

root="$(cd "$(dirname "$0")/.." && pwd)"
work="${CHECK_IMAGE_WORK:-/var/tmp/footfall-check-image}"
mirror="${DEBIAN_MIRROR:-http://deb.debian.org/debian}"
tag="localhost/footfall:check"

for tool in podman debootstrap chroot git python3 mount; do
  if ! command -v "$tool" >/dev/null; then
    echo "check-image: $tool is missing (sudo bash scripts/install-deps.sh --image)" >&2
    exit 2
  fi
done
if [[ "$(id -u)" != 0 ]]; then
  echo "check-image: run as root (debootstrap, podman's chroot isolation and chroot need it)" >&2
  exit 2
fi

# Storage of its own (vfs: no overlay mounts, which nested containers may not allow), so that the
# check neither reads nor changes the machine's other images.
podman_cmd=(podman --root "$work/storage" --runroot "$work/run" --storage-driver vfs)
mkdir -p "$work"
runtime="$work/runtime"
server_pid=""
mounted=()
cleanup() {
  if [[ -n "$server_pid" ]]; then kill "$server_pid" 2>/dev/null || true; fi
  for m in "${mounted[@]}"; do umount -l "$m" 2>/dev/null || true; done
}
trap cleanup EXIT
fail() {
  echo "check-image: FAILED: $*" >&2
  exit 1
}
step() { echo "check-image: [$(date -u +%H:%M:%S)] $*"; }

# 1. The base image.
if [[ "${KEEP_BASE:-0}" == 1 ]] && "${podman_cmd[@]}" image exists localhost/debian:12; then
  step "base: reusing localhost/debian:12"
else
  step "base: debootstrap --variant=minbase bookworm ($mirror)"
  rm -rf "$work/base"
  debootstrap --variant=minbase bookworm "$work/base" "$mirror" >"$work/debootstrap.log" 2>&1 ||
    fail "debootstrap (log: $work/debootstrap.log)"
  rm -rf "$work/base/var/cache/apt/archives/"*.deb "$work/base/var/lib/apt/lists/"*
  tar -C "$work/base" -c . | "${podman_cmd[@]}" import - localhost/debian:12 >/dev/null
  rm -rf "$work/base"
fi
"${podman_cmd[@]}" tag localhost/debian:12 docker.io/library/debian:12 \
  docker.io/library/debian:12-slim

# 2. A clean clone.
step "source: a clean clone of $(git -C "$root" rev-parse --short HEAD)"
rm -rf "$work/src"
git clone --quiet --no-hardlinks "$root" "$work/src"
git -C "$work/src" checkout --quiet "$(git -C "$root" rev-parse HEAD)"

# 3. The build (its build stage runs the test suite).
step "build: podman build --isolation chroot --network host (log: $work/build.log)"
if ! "${podman_cmd[@]}" build --isolation chroot --network host --pull=never \
  -f "$work/src/docker/Dockerfile" -t "$tag" "$work/src" >"$work/build.log" 2>&1; then
  tail -n 40 "$work/build.log" >&2
  fail "podman build (log: $work/build.log)"
fi
grep -E '^[0-9]+% tests passed|tests passed, [0-9]+ tests failed|^Total Test time' \
  "$work/build.log" || true

# 4. The runtime stage's filesystem.
step "export: the runtime stage's filesystem to $runtime"
rm -rf "$runtime"
mkdir -p "$runtime"
cid="$("${podman_cmd[@]}" create "$tag")"
"${podman_cmd[@]}" export "$cid" | tar -C "$runtime" -x
"${podman_cmd[@]}" rm "$cid" >/dev/null
config="$("${podman_cmd[@]}" image inspect --format '{{json .Config}}' "$tag")"

# 5. Serve under chroot, as the image would.
mkdir -p "$runtime/proc" "$runtime/dev"
mount -t proc proc "$runtime/proc" && mounted+=("$runtime/proc")
mount --rbind /dev "$runtime/dev" && mounted+=("$runtime/dev")
port="$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
# The ENTRYPOINT and CMD, with --listen pointed at loopback; the USER's ids and the WORKDIR.
mapfile -t command < <(CONFIG="$config" PORT="$port" python3 -c '
import json, os
c = json.loads(os.environ["CONFIG"])
argv = (c.get("Entrypoint") or []) + (c.get("Cmd") or [])
for i, a in enumerate(argv):
    if a == "--listen":
        argv[i + 1] = "127.0.0.1:" + os.environ["PORT"]
print("\n".join(argv))')
user="$(CONFIG="$config" python3 -c 'import json,os; print(json.loads(os.environ["CONFIG"]).get("User") or "root")')"
workdir="$(CONFIG="$config" python3 -c 'import json,os; print(json.loads(os.environ["CONFIG"]).get("WorkingDir") or "/")')"
uid="$(awk -F: -v u="$user" '$1 == u || $3 == u {print $3 ":" $4}' "$runtime/etc/passwd")"
[[ -n "$uid" ]] || fail "user $user is not in the image's /etc/passwd"
step "serve: chroot --userspec=$uid ${command[*]} (user $user, in $workdir)"
in_root() { chroot --userspec="$uid" "$runtime" /usr/bin/env HOME="$workdir" "$@"; }
# shellcheck disable=SC2016  # expanded by the image's sh
in_root /bin/sh -c 'cd "$1" && shift && exec "$@"' sh "$workdir" "${command[@]}" \
  >"$work/server.log" 2>&1 &
server_pid=$!

healthy=0
for _ in $(seq 1 100); do
  if ! kill -0 "$server_pid" 2>/dev/null; then
    cat "$work/server.log" >&2
    fail "footfall-server exited at start (log above)"
  fi
  if in_root footfall-cli --server "127.0.0.1:$port" --timeout-ms 2000 health \
    >"$work/health.json" 2>&1; then
    healthy=1
    break
  fi
  sleep 0.2
done
((healthy == 1)) || fail "no SERVING health answer in 20 s: $(cat "$work/health.json")"
step "health: $(tr -d ' \n' <"$work/health.json")"

in_root footfall-cli --server "127.0.0.1:$port" --timeout-ms 5000 correct demo 1 0.12 0 \
  >"$work/correct.json" 2>&1 || fail "Correct: $(cat "$work/correct.json")"
# The demo level's floor is at y = 0 around (1, 0): the foot, its ankle given 0.12 m up, is
# grounded there with a position weight above 0, and every number is finite.
python3 - "$work/correct.json" <<'EOF' || fail "Correct answered: $(cat "$work/correct.json")"
import json, math, sys
answer = json.load(open(sys.argv[1]))
feet = answer["characters"][0]["feet"]
assert len(feet) == 1, feet
foot = feet[0]
ik = [float(foot["ik_position"].get(k, 0.0)) for k in "xyz"]
weight = float(foot.get("position_weight", 0.0))
ground = [float(foot["ground_point"].get(k, 0.0)) for k in "xyz"]
assert all(math.isfinite(v) for v in ik + ground + [weight]), foot
assert foot.get("grounded") is True and weight > 0.0, foot
assert abs(ground[0] - 1.0) < 0.05 and abs(ground[1]) < 0.05 and abs(ground[2]) < 0.05, ground
assert abs(ik[0] - 1.0) < 0.05 and -0.05 < ik[1] < 0.3 and abs(ik[2]) < 0.05, ik
print("check-image: Correct: ankle at (%.3f, %.3f, %.3f) on ground (%.3f, %.3f, %.3f), "
      "weight %.2f, level version %s" % (*ik, *ground, weight, answer.get("level_version")))
EOF

kill -TERM "$server_pid"
rc=0
wait "$server_pid" || rc=$?
server_pid=""
((rc == 0)) || fail "footfall-server exited $rc on SIGTERM (log: $work/server.log)"
step "OK: $tag built from a clean clone (tests passed in its build stage); its runtime stage served health and a Correct call under chroot and exited 0 on SIGTERM"
