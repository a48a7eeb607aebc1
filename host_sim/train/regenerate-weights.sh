#!/usr/bin/env bash
# Regenerates every trained artefact: policy (PPO), estimator (LSTM), the decision table, and
# the generated C++ of all three. Resumable: rerun the same command after an interruption; the
# policy continues from its checkpoint, finished stages are skipped, and the estimator and the
# table are made again only when the policy they were made from changed (to redo one anyway,
# delete WEIGHTS_DIR/estimator.safetensors or WEIGHTS_DIR/decision_table.json).
#
# usage: regenerate-weights.sh [--smoke] BIN_DIR RUN_DIR [WEIGHTS_DIR [GENERATED_DIR]]
#   BIN_DIR        folder with quadfx-train, quadfx-codegen and quadfx-sim (e.g. build/host/bin)
#   RUN_DIR        checkpoints and logs (e.g. runs/regen; git-ignored under runs/)
#   WEIGHTS_DIR    exported safetensors/specs/calibration sets (default RUN_DIR/weights;
#                  the committed ones live in weights/)
#   GENERATED_DIR  quadfx-codegen output (default RUN_DIR/generated; committed: weights/generated)
#   --smoke        CI version: a few iterations and tiny rollouts, starts from scratch
#   --dry-run      print the policy stages' quadfx-train commands and stop (needs quadfx-train)
# The policy stages, their iterations and options are in recipe.json (next to this script,
# compiled into quadfx-train: `quadfx-train policy --list-stages`; each is run as
# `quadfx-train policy --stage NAME`); each stage's 'until_env' environment variable there
# overrides where it ends (e.g. QUADFX_STAGE1=350). Environment: QUADFX_ENVS (envs per
# iteration, default the recipe's), QUADFX_FALL_PENALTY (reward -P on a fall, {fall} in the
# recipe; default its "values"),
#              QUADFX_CONTACT (tanh|binary, default tanh),
#              QUADFX_TRAIN_LAUNCH (a launcher put before quadfx-train, e.g. "mpirun -np 2";
#              quadfx-train then gets --mpi),
#              QUADFX_TRAIN_ARGS (options added to every policy stage, e.g. "--shards 2
#              --learner-threads 2": the PPO update on both cores of a two-core machine).
set -euo pipefail
if [[ "${1:-}" == "-h" || "${1:-}" == "--help" ]]; then sed -n '2,/^set -euo/{/^#/p}' "$0"; exit 0; fi

smoke=0 dry=0
if [[ "${1:-}" == "--smoke" ]]; then smoke=1; shift; fi
if [[ "${1:-}" == "--dry-run" ]]; then dry=1; shift; fi
if [[ $# -lt 2 ]]; then
  sed -n '2,/^set -euo/{/^#/p}' "$0" >&2  # the header comment
  exit 2
fi
bin=$1
run=$2
weights=${3:-$run/weights}
gen=${4:-$run/generated}
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
train=$bin/quadfx-train
codegen=$bin/quadfx-codegen
sim=$bin/quadfx-sim
for exe in "$train" "$codegen" "$sim"; do
  [[ -x $exe || ($dry == 1 && $exe != "$train") ]] || { echo "regenerate-weights: $exe not found or not executable (build it first)" >&2; exit 2; }
done
launch=()
[[ -n ${QUADFX_TRAIN_LAUNCH:-} ]] && read -r -a launch <<< "$QUADFX_TRAIN_LAUNCH"
extra=()
[[ -n ${QUADFX_TRAIN_ARGS:-} ]] && read -r -a extra <<< "$QUADFX_TRAIN_ARGS"

if [[ $smoke == 1 ]]; then
  rm -rf "$run"
  estimator_args=(--envs 4 --rounds 1 --seconds 4 --epochs 2 --seq-len 50)
  sweep_args=(--mu 0.2,1.0 --speeds 0,1.0 --offsets=-0.05,0 --seeds 1 --seconds 3)
else
  estimator_args=()
  sweep_args=()
fi
contact=${QUADFX_CONTACT:-tanh}
[[ $dry == 1 ]] || mkdir -p "$run" "$weights" "$gen"
start=$(date +%s)

# 1. Policy, in the stages the committed policy went through (each resumes from the checkpoint;
#    a stage the checkpoint is already past does nothing):
#    automatic curriculum -> every gait at level 3 -> trot only with slippery floors and a fall
#    penalty (level 3 held) -> the same with the friction-matched CoM cue, exported (the trot policy); then a
#    new run from that export (fresh critic) that learns pronk, pace and bound at 3-4 Hz on
#    floors of mu >= 0.5 while its trot is held to the trot policy's (anchor), exported (the
#    gaits policy); then a third run from that export that re-learns pronk, pace and bound at
#    3.5-4 Hz on the reference gait whose longer stance fades out by 4 Hz (reference_controller.hpp),
#    trot held to the gaits policy's, exported; then a fourth run from that export with the
#    stance-airborne penalty (feet on the ground when the schedule says stance; weight 0.1,
#    then 0.2), trot held to the 4 Hz policy's, exported; then a fifth run from that export that
#    makes the body follow the CoM command (trot), then brings every gait back at 2.5 - 4 Hz with
#    heavier velocity and yaw-rate tracking, exported; then a sixth run from that export with the
#    heading hold in the loop, the feet brought down on the schedule, then lifted on it (swing
#    force) and the CoM term raised, and last the position hold in the loop (gain 0.5 on the
#    load-weighted odometry), then export + codegen (recipe.json: every stage).
policy_stage() {  # policy_stage OUT_DIR UNTIL_ITERATION EXTRA_ARGS...
  local out=$1 until=$2; shift 2
  local resume=()
  [[ -f $out/checkpoint.pt ]] && resume=(--resume)
  local mpi=()
  ((${#launch[@]})) && mpi=(--mpi)
  "${launch[@]}" "$train" policy "${mpi[@]}" "${common[@]}" --iterations "$until" "${resume[@]}" "$@" "${extra[@]}" --contact "$contact" --out "$out"
}
fall=(--fall-penalty "${QUADFX_FALL_PENALTY:-20}")
last_iteration() {  # last_iteration RUN_FOLDER: the last iteration in its progress.csv + 1 (0: none)
  [[ -s $1/progress.csv ]] || { echo 0; return; }
  awk -F, 'NR > 1 && $1 != "" { n = $1 + 1 } END { print n + 0 }' "$1/progress.csv"
}
if [[ $smoke == 0 ]]; then
  # The stages of recipe.json, in order, each run by quadfx-train policy --stage (its options,
  # its end iteration or its until_env variable, --resume when its folder has a checkpoint).
  # ETA of the whole regeneration: the policy iterations left at the rate this invocation has
  # measured (0.7 s per iteration, two cores, until a stage has run), plus the estimator and the
  # sweep (25 and 14 min as measured side by side: README; here one after the other).
  mapfile -t stages < <("$train" policy --list-stages)
  ((${#stages[@]})) || { echo "regenerate-weights: $train policy --list-stages listed no stage" >&2; exit 1; }
  read -r _ _ total _ <<< "${stages[-1]}"
  after_policy_s=$(( (25 + 14) * 60 ))
  trained=0 k=0 prev=0
  for line in "${stages[@]}"; do
    read -r name folder until _ <<< "$line"
    k=$((k + 1))
    stage=(--stage "$name" --run-dir "$run" --value weights="$weights" --value generated="$gen" --value codegen="$codegen")
    [[ -n ${QUADFX_FALL_PENALTY:-} ]] && stage+=(--value fall="$QUADFX_FALL_PENALTY")
    [[ -n ${QUADFX_ENVS:-} ]] && stage+=(--envs "$QUADFX_ENVS")
    stage+=(--contact "$contact" "${extra[@]}")
    if [[ $dry == 1 ]]; then
      echo "$name: $("$train" policy "${stage[@]}" --dry-run)"
      prev=$until
      continue
    fi
    have=$(last_iteration "$run/$folder")
    ((have < prev)) && have=$prev
    elapsed=$(( $(date +%s) - start ))
    rate=0.7
    ((trained > 0)) && rate=$(awk "BEGIN { print $elapsed / $trained }")
    left=$(( total - (have > until ? until : have) ))
    eta=$(awk "BEGIN { printf \"%d\", $left * $rate + $after_policy_s }")
    printf 'regenerate-weights: stage %d/%d %s (iterations %d - %d, from %d) | elapsed %d min | ETA %d min (%s s/iteration)\n' \
      "$k" "${#stages[@]}" "$name" "$prev" "$until" "$have" $((elapsed / 60)) $((eta / 60)) "$rate"
    mpi=()
    ((${#launch[@]})) && mpi=(--mpi)
    "${launch[@]}" "$train" policy "${mpi[@]}" "${stage[@]}"
    now=$(last_iteration "$run/$folder")
    ((now > have)) && trained=$((trained + now - have))
    prev=$until
  done
  [[ $dry == 1 ]] && exit 0
else
  common=(--envs 8 --steps 8 --calibration-samples 64 --checkpoint-every 1)
  trot=$run/trot-policy
  policy_stage "$run/policy" 2 --com-cue 0.5 "${fall[@]}" --export-dir "$trot"
  # Resume check: one more iteration from the checkpoint.
  policy_stage "$run/policy" 3 --no-export | tee "$run/resume.log"
  grep -q "resumed .* at iteration 2" "$run/resume.log"
  # A run from an export counts on from the export's iterations: fewer is an error, not a no-op.
  if "$train" policy "${common[@]}" --iterations 1 --init-from "$trot/policy.safetensors" --no-export \
      --out "$run/too-few" 2> "$run/too-few.err"; then
    echo "regenerate-weights: --iterations 1 from a 2-iteration export did not fail" >&2; exit 1
  fi
  grep -q "already trained for 2 iterations" "$run/too-few.err"
  policy_stage "$run/gaits" 5 --init-from "$trot/policy.safetensors" --critic-warmup 1 \
    --anchor "$trot/policy.safetensors" --anchor-weight 1 --trot-share 0.15 --other-gaits-mu-min 0.5 \
    --export-dir "$run/gaits-policy" | tee "$run/gaits.log"
  grep -q "initialised the actor from .* (2 iterations" "$run/gaits.log"
  policy_stage "$run/duty" 7 --init-from "$run/gaits-policy/policy.safetensors" --critic-warmup 1 \
    --anchor "$run/gaits-policy/policy.safetensors" --anchor-weight 1 --other-gaits-freq-min 3.5 \
    --export-dir "$run/duty-policy" | tee "$run/duty.log"
  grep -q "initialised the actor from .* (5 iterations" "$run/duty.log"
  touchdown=(--init-from "$run/duty-policy/policy.safetensors" --critic-warmup 1
             --anchor "$run/duty-policy/policy.safetensors" --anchor-weight 1 --other-gaits-freq-min 3.5)
  policy_stage "$run/touchdown" 8 "${touchdown[@]}" --stance-airborne-weight 0.1 --no-export | tee "$run/touchdown.log"
  grep -q "initialised the actor from .* (7 iterations" "$run/touchdown.log"
  policy_stage "$run/touchdown" 9 "${touchdown[@]}" --stance-airborne-weight 0.2 \
    --export-dir "$run/touchdown-policy"
  policy_stage "$run/com" 10 --init-from "$run/touchdown-policy/policy.safetensors" --critic-warmup 1 --trot-share 1.0 \
    --com-cue 0 --reward-weight com_height=-50 --no-export
  policy_stage "$run/com" 11 --trot-share 0.4 --other-gaits-freq-min 2.5 --reward-weight com_height=-50 \
    --reward-weight yaw_rate=0.3 --heading-gain 1.0 --reward-weight heading=0.5 --mirror-weight 1.0 --entropy-coef 0.002 --export-dir "$weights" --codegen-out "$gen" --codegen "$codegen"
  # The stance-airborne term is weighted in by its option only (a weighted mean of 0 without it).
  airborne() {  # airborne PROGRESS_CSV: the last row's weighted stance-airborne reward
    awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == "rew_stance_airborne") c = i } END { print $c }' "$1"
  }
  awk "BEGIN { exit !($(airborne "$run/touchdown/progress.csv") < 0 && $(airborne "$run/duty/progress.csv") == 0) }" || {
    echo "regenerate-weights: --stance-airborne-weight did not weight the stance-airborne term" >&2; exit 1; }
fi

# Steps 2 and 3 depend on the policy only: each records the SHA-256 of the policy it was made
# from and is skipped while that still matches. (Not file times: the last policy stage re-exports
# its files on every run, so a rerun of a finished run would train the estimator and sweep again.)
policy_sum=$(sha256sum "$weights/policy.safetensors" | cut -d' ' -f1)
from_policy() {  # from_policy WHAT OUTPUT STAMP COMMAND...: COMMAND makes OUTPUT unless STAMP holds the policy's sum
  local what=$1 output=$2 stamp=$3
  shift 3
  if [[ -f $output && -f $stamp && "$(cat "$stamp")" == "$policy_sum" ]]; then
    echo "regenerate-weights: $what up to date (made from this policy)"
    return
  fi
  "$@"
  echo "$policy_sum" > "$stamp"
}

# 2. Estimator: resumed from its checkpoint when that was started from this policy, else from scratch.
estimator_run() {
  local resume=() mpi=()
  if [[ -f $run/estimator/checkpoint.pt && "$(cat "$run/estimator.started.sha256" 2> /dev/null)" == "$policy_sum" ]]; then
    resume=(--resume)
  else
    rm -rf "$run/estimator"
    echo "$policy_sum" > "$run/estimator.started.sha256"
  fi
  ((${#launch[@]})) && mpi=(--mpi)
  "${launch[@]}" "$train" estimator "${mpi[@]}" "${estimator_args[@]}" "${resume[@]}" --policy "$weights/policy.safetensors" \
    --out "$run/estimator" --export-dir "$weights" --codegen-out "$gen" --codegen "$codegen"
}
estimator_step() {
  from_policy estimator "$weights/estimator.safetensors" "$run/estimator.policy.sha256" estimator_run
}

# 3. Decision table (CoM height from friction estimate and speed), derived by a sweep of the new
#    policy at fixed CoM heights (float inference of the exported weights: they are not compiled
#    into quadfx-sim yet; fixed point differs from float by well under 1%).
table_step() {
  from_policy "decision table" "$weights/decision_table.json" "$run/decision_table.policy.sha256" \
    /usr/bin/env python3 "$here/sweep_decision_table.py" "${sweep_args[@]}" --sim "$sim" --float --weights "$weights" \
    --out "$weights/decision_table.json" --csv "$run/decision_sweep.csv"
}

estimator_step
table_step
if [[ $smoke == 1 ]]; then
  # Resume check: with the policy unchanged, both steps are skipped.
  [[ $(estimator_step) == *"up to date"* && $(table_step) == *"up to date"* ]] || {
    echo "regenerate-weights: the estimator or table step reran on an unchanged policy" >&2; exit 1; }
fi
"$codegen" generate --out-dir "$gen" "$weights/decision_table.json"

for f in quadfx/weights/{policy.hpp,policy.cpp,estimator.hpp,estimator.cpp}; do
  [[ -s $gen/$f ]] || { echo "regenerate-weights: $gen/$f missing" >&2; exit 1; }
done
echo "regenerate-weights: done in $(( $(date +%s) - start )) s; weights in $weights, code in $gen"
