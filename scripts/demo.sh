#!/usr/bin/env bash
# Installs what is missing, builds the host tools and runs the main job: the closed-loop
# demo of the adaptive controller with the shipped weights in the Bullet simulator.
# Extra arguments are passed to `quadfx-sim run` (`build/host/bin/quadfx-sim run --help` lists
# them). Usage: scripts/demo.sh [quadfx-sim run options]
set -euo pipefail
if [[ "${1:-}" == "-h" || "${1:-}" == "--help" ]]; then sed -n '2,/^set -euo/{/^#/p}' "$0"; exit 0; fi
cd "$(dirname "$0")/.."

scripts/install-deps.sh
cmake --preset host >/dev/null
cmake --build --preset host

out=${QUADFX_DEMO_OUT:-out/demo}
controller=adaptive
if ! build/host/bin/quadfx-sim controllers 2>/dev/null | grep -q '^adaptive'; then
  echo "demo: this quadfx-sim has no adaptive controller (trained networks missing from weights/generated?)" >&2
  exit 1
fi
# The paper's low-friction case: ground mu 0.05 against a foot of 1.0, averaged as PhysX does
# (effective 0.525), trot at 1.5 m/s.
build/host/bin/quadfx-sim run --controller "${controller}" --gait trot --vx 1.5 --freq 3 \
  --mu 0.05 --combine average --seconds 20 --seed 1 --out "${out}" --plot --replay "$@"
# The replay in the 3D viewer as one self-contained page (no network needed to open it).
build/host/bin/quadfx-sim view "${out}" --html "${out}/viewer.html" >/dev/null
echo "demo: outputs in ${out}/"
echo "demo: 3D replay: open ${out}/viewer.html in a browser, or serve it with: build/host/bin/quadfx-sim view ${out}"
