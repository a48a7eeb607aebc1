#!/usr/bin/env bash
# Installs the Debian packages quadfx needs, only those that are missing (fast when all are
# present). Usage: scripts/install-deps.sh [--no-torch]
set -euo pipefail
if [[ "${1:-}" == "-h" || "${1:-}" == "--help" ]]; then sed -n '2,/^set -euo/{/^#/p}' "$0"; exit 0; fi

packages=(
  cmake g++ make pkg-config
  libeigen3-dev libbullet-dev nlohmann-json3-dev libcli11-dev
  googletest libgtest-dev libgmock-dev libbenchmark-dev
  gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib
  qemu-system-arm
  gnuplot-nox python3-matplotlib python3-numpy
  parallel
  clang libclang-rt-14-dev
  chromium fonts-liberation  # the viewer's browser test (headless) and its page's text
)
if [[ "${1:-}" != "--no-torch" ]]; then
  packages+=(libtorch-dev libopenblas0-pthread python3-torch)  # python3-torch: codegen/import (for /usr/bin/python3)
  packages+=(libopenmpi-dev openmpi-bin)  # quadfx-train policy --mpi (optional: the trainer builds without)
fi

# The viewer (viewer/) needs node and npm: Debian's unless a node with npm is already there
# (a NodeSource nodejs carries its own npm, which Debian's npm package would conflict with).
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  packages+=(nodejs npm)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#packages[@]} packages present"
else
  echo "install-deps: installing ${missing[*]}"
  SUDO=""
  if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The viewer's npm packages, as pinned in viewer/package-lock.json (npm ci, only when missing).
"$(dirname "$0")/../viewer/build.sh" --deps-only
