#!/usr/bin/env bash
# contact_by_phase.py counts contact agreement as quadfx-sim's metrics do: the figure it prints
# for a run's timeseries equals the run's summary.json contact_agreement.
# usage: contact_by_phase_test.sh QUADFX_SIM PYTHON SCRIPT WORK_DIR
set -euo pipefail
sim=$1 py=$2 script=$3 dir=$4
rm -rf "$dir"
"$sim" run --controller reference --gait bound --vx 0.5 --seconds 4 --out "$dir" > /dev/null
want=$("$py" -c 'import json, sys; print("%.3f" % json.load(open(sys.argv[1]))["contact_agreement"])' "$dir/summary.json")
got=$("$py" "$script" "$dir/timeseries.csv" | sed -n 's/.*contact agreement \([0-9.]*\).*/\1/p')
echo "summary.json $want, contact_by_phase.py $got"
[[ -n $got && $got == "$want" ]]
# Bad input: a clear error and a non-zero exit.
if "$py" "$script" "$dir/summary.json" 2> "$dir/err.txt"; then echo "accepted a non-timeseries file" >&2; exit 1; fi
grep -q "not a quadfx-sim timeseries.csv" "$dir/err.txt"
