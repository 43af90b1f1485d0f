#!/usr/bin/env bash
# gaitsweep set-up: installs the Debian 12 packages the project needs (only those that are
# missing; non-interactive, idempotent) and builds the project in Release into build/.
#
#   deploy/setup.sh              install what is missing, then configure and build
#   deploy/setup.sh --no-build   install only
#   BUILD_DIR=out deploy/setup.sh  build elsewhere
#   GAITSWEEP_ARCH=portable deploy/setup.sh  build for any x86-64 (the container image does;
#                                 by default the build uses x86-64-v3, AVX2 and FMA, where this
#                                 machine runs it)
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${BUILD_DIR:-$here/build}"
jobs="${JOBS:-2}"

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev coinor-libipopt-dev liblapack-dev libzmq3-dev cppzmq-dev
  libsqlite3-dev sqlite3 libprotobuf-dev protobuf-compiler
  libsimbody-dev libsvm-dev liburdfdom-dev libconsole-bridge-dev
  libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev nlohmann-json3-dev
  libspdlog-dev libtomlplusplus-dev iproute2 bc libopenblas0-serial python3-yaml
  python3-dev pybind11-dev python3-numpy libcairo2-dev
  libcpp-httplib-dev chromium chromium-driver python3-selenium fonts-dejavu-core
  slurm-wlm munge curl procps
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]})); then
  echo "setup: installing ${#missing[@]} missing package(s): ${missing[*]}"
  sudo=""
  if [[ $(id -u) -ne 0 ]]; then
    command -v sudo >/dev/null || { echo "setup: need root (or sudo) to install packages" >&2; exit 1; }
    sudo="sudo"
  fi
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "setup: all ${#packages[@]} packages present"
fi

[[ "${1:-}" == "--no-build" ]] && exit 0

# The instruction set: x86-64-v3 where this machine runs it (glibc's loader says which levels
# it supports), else the compiler's portable default.
arch="${GAITSWEEP_ARCH:-auto}"
if [[ "$arch" == auto ]]; then
  arch=""
  for loader in /lib64/ld-linux-x86-64.so.2 /lib/x86_64-linux-gnu/ld-linux-x86-64.so.2; do
    if [[ -x "$loader" ]] && "$loader" --help 2>/dev/null | grep -q "x86-64-v3 (supported"; then
      arch="x86-64-v3"
      break
    fi
  done
fi
[[ "$arch" == portable ]] && arch=""
echo "setup: compiling for ${arch:-the portable x86-64 default}"
cmake -S "$here" -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DGAITSWEEP_ARCH="$arch" >/dev/null
cmake --build "$build_dir" -j"$jobs"
echo "setup: built $build_dir/cli/gaitsweep"
