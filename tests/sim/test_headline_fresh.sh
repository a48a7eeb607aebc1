#!/usr/bin/env bash
# The README's headline table against the current code: sweeps the cells of a few of its lines
# (tests/sim/headline_grid.json: the report grid's own cells) with this build and checks that
# the lines they make stand in README.md verbatim. A change of behaviour that moves a figure of
# those lines fails here; regenerate the report (host_sim/report/regenerate.sh) and the README's
# table with it.
# usage: test_headline_fresh.sh QUADFX_SIM GRID README WORK_DIR
set -euo pipefail
sim=$1 grid=$2 readme=$3 work=$4
rm -rf "$work"
mkdir -p "$work"
"$sim" sweep "$grid" --out "$work/rows.jsonl" --jobs 2 --quiet
"$sim" report "$work/rows.jsonl" --headline --check "$readme" --covered
