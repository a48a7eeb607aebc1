#!/usr/bin/env bash
# Measures how long each policy stage of recipe.json takes per PPO iteration where it runs and
# projects the policy part of regenerate-weights.sh from it, before hours are spent on it.
#
# usage: time-stages.sh [--iterations N] [--only STAGE,...] BIN_DIR POLICY OUT_DIR
#   BIN_DIR   folder with quadfx-train (e.g. build/host/bin)
#   POLICY    an exported policy (e.g. weights/policy.safetensors): every stage starts from it, so
#             every stage is timed on a policy that walks (the weights do not change the cost)
#   OUT_DIR   scratch folder for the timing runs (its stage folders are replaced)
#   --iterations N   iterations timed per stage (default 12; the first 2 are not counted)
#   --only S1,S2     time these stages only (`quadfx-train policy --list-stages` names them); the
#                    total is then theirs
# Each stage runs as `quadfx-train policy --stage NAME`, its own options with a few given over
# them (from POLICY, anchored to POLICY where the stage anchors, no critic-only warm-up, no export
# or checkpoint): what differs between stages (envs, anchor, mirror loss, heading and position
# holds) is what the timing sees. QUADFX_TRAIN_LAUNCH and
# QUADFX_TRAIN_ARGS are honoured as regenerate-weights.sh honours them (e.g.
# QUADFX_TRAIN_LAUNCH="mpirun -np 2 --bind-to none"), and QUADFX_ENVS (envs per iteration). Prints one line per stage (iterations in the
# recipe, seconds per iteration: collection + learning from progress.csv, the stage's minutes)
# and the total; the estimator and the decision-table sweep come on top.
set -euo pipefail
if [[ "${1:-}" == "-h" || "${1:-}" == "--help" ]]; then sed -n '2,/^set -euo/{/^#/p}' "$0"; exit 0; fi

iterations=12 only=
while [[ "${1:-}" == --iterations || "${1:-}" == --only ]]; do
  case $1 in
    --iterations)
      [[ "${2:-}" =~ ^[0-9]+$ && "$2" -ge 3 ]] || { echo "time-stages: --iterations needs a whole number of at least 3" >&2; exit 2; }
      iterations=$2 ;;
    --only)
      [[ -n "${2:-}" ]] || { echo "time-stages: --only needs comma-separated stage names" >&2; exit 2; }
      only=,$2, ;;
  esac
  shift 2
done
if [[ $# -ne 3 || "$1" == -* ]]; then
  sed -n '2,/^set -euo/{/^#/p}' "$0" >&2
  exit 2
fi
train=$1/quadfx-train
policy=$2
out=$3
[[ -x $train ]] || { echo "time-stages: $train not found or not executable (build it first)" >&2; exit 2; }
[[ -f $policy ]] || { echo "time-stages: POLICY $policy: no such file" >&2; exit 2; }
[[ $out != *" "* ]] || { echo "time-stages: OUT_DIR must not contain spaces: $out" >&2; exit 2; }
# The export's iteration count: the run counts on from it (safetensors metadata "iterations").
have=$(/usr/bin/python3 - "$policy" <<'EOF'
import json, os, struct, sys
try:
    with open(sys.argv[1], 'rb') as f:
        n = struct.unpack('<Q', f.read(8))[0]
        if n > os.path.getsize(sys.argv[1]) - 8: sys.exit(1)
        meta = json.loads(f.read(n)).get('__metadata__', {})
    print(int(meta.get('iterations', 0)))
except (ValueError, struct.error, AttributeError):
    sys.exit(1)
EOF
) || { echo "time-stages: POLICY $policy is not a safetensors export" >&2; exit 2; }
launch=()
[[ -n ${QUADFX_TRAIN_LAUNCH:-} ]] && read -r -a launch <<< "$QUADFX_TRAIN_LAUNCH"
extra=()
[[ -n ${QUADFX_TRAIN_ARGS:-} ]] && read -r -a extra <<< "$QUADFX_TRAIN_ARGS"
mpi=()
((${#launch[@]})) && mpi=(--mpi)
mkdir -p "$out"

mapfile -t stages < <("$train" policy --list-stages)
((${#stages[@]})) || { echo "time-stages: $train policy --list-stages listed no stage" >&2; exit 1; }
names=,
for line in "${stages[@]}"; do read -r name _ <<< "$line"; names+=$name,; done
IFS=, read -r -a wanted <<< "${only#,}"
for name in "${wanted[@]}"; do
  [[ $names == *",$name,"* ]] || { echo "time-stages: --only: no stage '$name'; the stages: ${names:1:-1}" >&2; exit 2; }
done
total_s=0 prev=0 timed=0
printf '%-20s %12s %8s %8s\n' stage iterations s/iter min
for line in "${stages[@]}"; do
  read -r name run_folder until _ <<< "$line"
  if [[ -n $only && $only != *",$name,"* ]]; then
    prev=$until
    continue
  fi
  dir=$out/$name
  rm -rf "$dir"
  envs=()
  [[ -n ${QUADFX_ENVS:-} ]] && envs=(--envs "$QUADFX_ENVS")
  # Options given after --stage replace the stage's; --anchor is read only where the stage's
  # --anchor-weight is above 0.
  if ! "${launch[@]}" "$train" policy "${mpi[@]}" --stage "$name" --run-dir "$dir" --init-from "$policy" \
      --anchor "$policy" --critic-warmup 0 --no-export --checkpoint-every 100000 "${envs[@]}" "${extra[@]}" \
      --iterations $((have + iterations)) > "$dir.log" 2>&1; then
    echo "time-stages: stage $name failed (log: $dir.log):" >&2
    tail -n 5 "$dir.log" >&2
    exit 1
  fi
  s=$(awk -F, 'NR == 1 { for (c = 1; c <= NF; ++c) col[$c] = c; next }
               NR > 3 { t += $col["collect_s"] + $col["learn_s"]; ++n }
               END { if (n) printf "%.3f", t / n }' "$dir/$run_folder/progress.csv")
  [[ -n $s ]] || { echo "time-stages: stage $name: no iteration timed in $dir/$run_folder/progress.csv" >&2; exit 1; }
  n=$((until - prev))
  min=$(awk "BEGIN { printf \"%.1f\", $n * $s / 60 }")
  total_s=$(awk "BEGIN { print $total_s + $n * $s }")
  printf '%-20s %12s %8s %8s\n' "$name" "$prev - $until" "$s" "$min"
  timed=$((timed + n))
  prev=$until
done
what="policy"
[[ -n $only ]] && what="the stages timed"
awk "BEGIN { printf \"%s, %d iterations: %.0f min\n\", \"$what\", $timed, $total_s / 60 }"
