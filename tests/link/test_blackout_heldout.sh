#!/usr/bin/env bash
# The failsafe ladder's blackout claim on held-out fault phases: the adaptive controller on the
# host loop, trot 1.0 m/s 2.5 Hz for 20 s, a sensor blackout of DUR s starting at 8 + 0.13 k s
# for fault seeds k = FIRST .. FIRST + COUNT - 1 (the ladder's defaults were screened on k = 1 -
# 10); passes when at least MIN_UPRIGHT runs stay upright and recover (--require-upright
# --require-recovery). The bounds and the command that measures their spread:
# tests/link/CMakeLists.txt, "Blackouts on held-out fault phases".
# usage: test_blackout_heldout.sh QUADFX_HIL DUR FIRST COUNT MIN_UPRIGHT
set -uo pipefail
hil=$1 dur=$2 first=$3 count=$4 min_upright=$5
upright=0 failed=()
for ((k = first; k < first + count; ++k)); do
  start=$(awk -v k="$k" 'BEGIN { printf "%.2f", 8 + 0.13 * k }')
  if "$hil" --board host --controller adaptive --vx 1.0 --freq 2.5 --seconds 20 --keep-going \
       --nan-burst "$start:$dur" --fault-seed "$k" --require-upright --require-recovery > /dev/null 2>&1; then
    upright=$((upright + 1))
  else
    failed+=("$k")
  fi
done
echo "blackout ${dur} s, fault seeds ${first} - $((first + count - 1)): upright and recovered in ${upright} of ${count}" \
     "(need ${min_upright}; not: ${failed[*]:-none})"
((upright >= min_upright))
