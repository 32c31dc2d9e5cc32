#!/usr/bin/env bash
# Installs every package footfall needs to build, test and run, from Debian 12's archive.
# Idempotent: packages already present are left alone. Run as root (or with sudo).
#   scripts/install-deps.sh            build + test dependencies (the default)
#   scripts/install-deps.sh --runtime  only the shared libraries the server binary needs
#   scripts/install-deps.sh --image    the tools of docker/check-image.sh (not needed to build)
set -euo pipefail

build_packages=(
  build-essential cmake ninja-build pkg-config git ca-certificates
  libgrpc++-dev libprotobuf-dev protobuf-compiler protobuf-compiler-grpc
  libembree-dev libglm-dev libtinygltf-dev nlohmann-json3-dev
  libcli11-dev libspdlog-dev libfmt-dev
  libgtest-dev libgmock-dev libbenchmark-dev libbullet-dev
  librsvg2-bin
  libssl-dev openssl
  clang libfuzzer-14-dev  # the libFuzzer targets (scripts/fuzz.sh)
  mono-mcs mono-runtime  # the Unity package's C# tests (ctest -L unity)
  python3-grpcio python3-protobuf python3-numpy python3-pytest  # client/python (label python)
  blender  # client/blender: the add-on's headless test (label blender)
  prometheus-cpp-dev libcivetweb-dev libjs-three  # --metrics and --viewer (server/observe)
  prometheus chromium libcurl4-openssl-dev        # their tests: real Prometheus, real browser
)
runtime_packages=(
  libgrpc++1.51 libgrpc29 libprotobuf32 libembree3-3 libtinygltf2d libspdlog1.10 libfmt9
  ca-certificates
  libssl3
  libprometheus-cpp-core1.0 libprometheus-cpp-pull1.0 libcivetweb1 libjs-three
)

# docker/check-image.sh: builds the Dockerfile with podman on a debootstrapped debian:12 base.
image_packages=(podman debootstrap git python3)

packages=("${build_packages[@]}")
if [[ "${1:-}" == "--runtime" ]]; then packages=("${runtime_packages[@]}"); fi
if [[ "${1:-}" == "--image" ]]; then packages=("${image_packages[@]}"); fi

sudo_cmd=()
if [[ "$(id -u)" != 0 ]]; then sudo_cmd=(sudo); fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
# Wait (up to 10 minutes) for another apt run to release the package lock, as on a fresh machine
# whose first boot is still updating, instead of failing at once.
apt_lock_wait=(-o DPkg::Lock::Timeout=600)
"${sudo_cmd[@]}" apt-get "${apt_lock_wait[@]}" update -qq
"${sudo_cmd[@]}" apt-get "${apt_lock_wait[@]}" install -y -qq --no-install-recommends "${missing[@]}"
