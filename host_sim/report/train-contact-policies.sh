#!/usr/bin/env bash
# Trains the policies of Table 5 (tanh against binary contact schedule): the same recipe and
# budget for both schedules, two training seeds each, exported into
# WEIGHTS_DIR/<schedule>/seed<N>/ (the report reads weights/contact/<schedule>/seed<N>/).
#
# The recipe is the first two stages of regenerate-weights.sh, from scratch: the automatic
# curriculum (levels 0 - 2, trot) to iteration 350, then every gait at level 3 (trot 50 %,
# pronk / pace / bound 50 %) to 725. The later stages of the shipped policy (anchored gait
# stages, CoM, yaw) take about 4 h per policy on two cores; this budget takes about 12 min.
# Resumable: rerun the same command; finished policies are skipped, a run continues from its
# checkpoint.
#
# usage: train-contact-policies.sh BIN_DIR RUN_DIR [WEIGHTS_DIR]
#   BIN_DIR      folder with quadfx-train (e.g. build/host/bin)
#   RUN_DIR      checkpoints and logs (e.g. runs/contact)
#   WEIGHTS_DIR  default weights/contact (the committed ones)
# Environment: QUADFX_CONTACT_SEEDS (default "1 2"), QUADFX_CONTACT_SCHEDULES (default
#              "tanh binary"), QUADFX_STAGE1 / QUADFX_STAGE2 (350, 725), QUADFX_ENVS (256).
set -euo pipefail
if [[ "${1:-}" == "-h" || "${1:-}" == "--help" ]]; then sed -n '2,/^set -euo/{/^#/p}' "$0"; exit 0; fi

if [[ $# -lt 2 || $# -gt 3 ]]; then
  sed -n '2,/^set -euo/{/^#/p}' "$0" >&2
  exit 2
fi
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
train=$1/quadfx-train
run=$2
weights=${3:-$repo/weights/contact}
[[ -x $train ]] || { echo "train-contact-policies: $train not found or not executable (build it first)" >&2; exit 2; }
stage1=${QUADFX_STAGE1:-350}
stage2=${QUADFX_STAGE2:-725}
common=(--envs "${QUADFX_ENVS:-256}" --init-std 0.3 --checkpoint-every 25 --velocity-target commanded)

for schedule in ${QUADFX_CONTACT_SCHEDULES:-tanh binary}; do
  for seed in ${QUADFX_CONTACT_SEEDS:-1 2}; do
    out=$run/$schedule/seed$seed
    dest=$weights/$schedule/seed$seed
    if [[ -f $dest/policy.safetensors ]] &&
       grep -q ", $stage2 iterations," "$dest/policy.spec.json" 2>/dev/null; then
      echo "train-contact-policies: $dest done ($stage2 iterations)"
      continue
    fi
    mkdir -p "$out" "$dest"
    echo "train-contact-policies: $schedule seed $seed -> $dest"
    resume=()
    [[ -f $out/checkpoint.pt ]] && resume=(--resume)
    "$train" policy "${common[@]}" --contact "$schedule" --seed "$seed" --iterations "$stage1" "${resume[@]}" \
      --no-export --out "$out"
    "$train" policy "${common[@]}" --contact "$schedule" --seed "$seed" --iterations "$stage2" --resume \
      --level 3 --export-dir "$dest" --out "$out"
  done
done
