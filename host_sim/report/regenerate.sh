#!/usr/bin/env bash
# Regenerates report/ in one command: the sweep of host_sim/report/paper_grid.json on every
# local core (resumable: cells already in OUT/rows.jsonl are skipped), then `quadfx-sim report`
# (tables, figures, the decision tables derived from the Figure 7 grid and their headers).
#
# usage: host_sim/report/regenerate.sh [--ci] [--fresh] [BIN_DIR] [OUT]
#   BIN_DIR  folder with quadfx-sim and quadfx-codegen (default build/host/bin)
#   OUT      report folder (default report/ at the repository root)
#   --ci     the small grid (host_sim/report/ci_grid.json), for CI
#   --fresh  discard the rows OUT already has and run every cell again
# The rows end up in OUT/rows.jsonl.gz (gzip -n: the same rows give the same bytes); the report
# can be remade from them alone: quadfx-sim report OUT/rows.jsonl.gz -o OUT.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
grid=$here/paper_grid.json
fresh=0
pos=()
for a in "$@"; do
  case "$a" in
    --ci) grid=$here/ci_grid.json ;;
    --fresh) fresh=1 ;;
    -h|--help) sed -n '2,/^set -euo/{/^#/p}' "$0"; exit 0 ;;
    -*) echo "regenerate.sh: unknown option $a" >&2; exit 2 ;;
    *) pos+=("$a") ;;
  esac
done
bin=${pos[0]:-$repo/build/host/bin}
out=${pos[1]:-$repo/report}
sim=$bin/quadfx-sim
[[ -x "$sim" ]] || { echo "regenerate.sh: $sim is not an executable (build the host preset)" >&2; exit 2; }
mkdir -p "$out"
rows=$out/rows.jsonl
if ((fresh)); then
  rm -f "$rows" "$rows.gz"
elif [[ -f "$rows.gz" && ! -f "$rows" ]]; then
  gzip -dc "$rows.gz" > "$rows.tmp" && mv "$rows.tmp" "$rows"
fi
start=$(date +%s)
"$sim" sweep "$grid" --out "$rows" --jobs "$(nproc)"
codegen=()
[[ -x "$bin/quadfx-codegen" ]] && codegen=(--codegen "$bin/quadfx-codegen")
"$sim" report "$rows" -o "$out" "${codegen[@]}"
gzip -n -f "$rows"
echo "regenerate.sh: $out in $(( $(date +%s) - start )) s"
