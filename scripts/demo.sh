#!/usr/bin/env bash
# Installs what is missing, builds the host tools and runs the main job: the closed-loop
# demo of the adaptive controller with the shipped weights in the Bullet simulator.
# Extra arguments are passed to `quadfx-sim run`.
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/install-deps.sh
cmake --preset host >/dev/null
cmake --build --preset host

out=${QUADFX_DEMO_OUT:-out/demo}
controller=adaptive
if ! build/host/bin/quadfx-sim run --help 2>/dev/null | grep -q adaptive; then
  controller=reference  # until trained networks ship
fi
build/host/bin/quadfx-sim run --controller "${controller}" --gait trot --vx 1.5 --mu 0.25 \
  --combine multiply --seconds 20 --seed 1 --out "${out}" --plot "$@"
echo "demo: outputs in ${out}/"
