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
# Environment: QUADFX_POLICY_ITERATIONS (default 2350: end of the trot stages),
#              QUADFX_STAGE1/2/3 (350, 725, 1800: where the stages end, see step 1),
#              QUADFX_GAIT_ITERATIONS (default 4000: end of the gait stage),
#              QUADFX_DUTY_ITERATIONS (default 4800: end of the 4 Hz stage),
#              QUADFX_TOUCHDOWN1 (default 6000: end of the stance-airborne stage at weight 0.1),
#              QUADFX_TOUCHDOWN_ITERATIONS (default 6400: end of the stance-airborne stage at
#              weight 0.2),
#              QUADFX_COM1 (default 6700: end of the CoM stage at com_height weight -20),
#              QUADFX_COM_ITERATIONS (default 6894: end of the CoM stage at weight -50),
#              QUADFX_FINAL1, QUADFX_FINAL2, QUADFX_FINAL3 (7400, 7700, 8125: where the all-gaits
#              stage raises the velocity and CoM weights, then rewards the shaped command),
#              QUADFX_FINAL_ITERATIONS (default 9225: end of the all-gaits stage),
#              QUADFX_HEADING1, QUADFX_HEADING2, QUADFX_HEADING3 (9925, 10725, 11350: where the
#              heading stage turns the hold off, raises the yaw-rate reward, turns the hold on),
#              QUADFX_HEADING_ITERATIONS (default 11950: end of the heading stage, the committed
#              policy),
#              QUADFX_FALL_PENALTY (default 20: reward -P on a fall in the two slippery-trot stages),
#              QUADFX_ENVS (default 256), QUADFX_CONTACT (tanh|binary, default tanh).
set -euo pipefail

smoke=0
if [[ "${1:-}" == "--smoke" ]]; then smoke=1; shift; fi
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
  [[ -x $exe ]] || { echo "regenerate-weights: $exe not found or not executable (build it first)" >&2; exit 2; }
done

if [[ $smoke == 1 ]]; then
  rm -rf "$run"
  estimator_args=(--envs 4 --rounds 1 --seconds 4 --epochs 2 --seq-len 50)
  sweep_args=(--mu 0.2,1.0 --speeds 0,1.0 --offsets=-0.05,0 --seeds 1 --seconds 3)
else
  estimator_args=()
  sweep_args=()
fi
contact=${QUADFX_CONTACT:-tanh}
mkdir -p "$run" "$weights" "$gen"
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
#    heavier velocity and yaw-rate tracking, then export + codegen.
policy_stage() {  # policy_stage OUT_DIR UNTIL_ITERATION EXTRA_ARGS...
  local out=$1 until=$2; shift 2
  local resume=()
  [[ -f $out/checkpoint.pt ]] && resume=(--resume)
  "$train" policy "${common[@]}" --iterations "$until" "${resume[@]}" "$@" --contact "$contact" --out "$out"
}
fall=(--fall-penalty "${QUADFX_FALL_PENALTY:-20}")
if [[ $smoke == 0 ]]; then
  common=(--envs "${QUADFX_ENVS:-256}" --init-std 0.3 --checkpoint-every 25 --velocity-target commanded)
  trot=$run/trot-policy
  policy_stage "$run/policy" "${QUADFX_STAGE1:-350}" --no-export
  policy_stage "$run/policy" "${QUADFX_STAGE2:-725}" --level 3 --no-export
  policy_stage "$run/policy" "${QUADFX_STAGE3:-1800}" --level 3 --hold-level --trot-share 1.0 "${fall[@]}" --no-export
  policy_stage "$run/policy" "${QUADFX_POLICY_ITERATIONS:-2350}" --level 3 --hold-level --trot-share 1.0 --com-cue 0.5 \
    "${fall[@]}" --export-dir "$trot"
  # The two stages that learn pronk, pace and bound from an export, trot held to it.
  gaits=(--anchor-gaits trot --anchor-weight 1 --level 3 --hold-level --trot-share 0.15 --other-gaits-vx-max 1.6
         --other-gaits-mu-min 0.5 --com-cue 0.5 --lr 2e-4)
  policy_stage "$run/gaits" "${QUADFX_GAIT_ITERATIONS:-4000}" "${gaits[@]}" --init-from "$trot/policy.safetensors" \
    --anchor "$trot/policy.safetensors" --critic-warmup 40 --other-gaits-freq-min 3 --export-dir "$run/gaits-policy"
  policy_stage "$run/duty" "${QUADFX_DUTY_ITERATIONS:-4800}" "${gaits[@]}" \
    --init-from "$run/gaits-policy/policy.safetensors" --anchor "$run/gaits-policy/policy.safetensors" \
    --critic-warmup 30 --other-gaits-freq-min 3.5 --export-dir "$run/duty-policy"
  touchdown=("${gaits[@]}" --init-from "$run/duty-policy/policy.safetensors"
             --anchor "$run/duty-policy/policy.safetensors" --critic-warmup 30 --other-gaits-freq-min 3.5)
  policy_stage "$run/touchdown" "${QUADFX_TOUCHDOWN1:-6000}" "${touchdown[@]}" --stance-airborne-weight 0.1 --no-export
  policy_stage "$run/touchdown" "${QUADFX_TOUCHDOWN_ITERATIONS:-6400}" "${touchdown[@]}" --stance-airborne-weight 0.2 \
    --export-dir "$run/touchdown-policy"
  # The CoM stage: Table 3's com_height weight (-0.08) is worth -0.0002 per step next to the
  # +0.14 of velocity tracking, so the body ignored the command; at -20, then -50, it follows.
  # Trot only, CoM offsets independent of the floor (--com-cue 0), every floor of level 4.
  com=(--level 4 --hold-level --trot-share 1.0 --com-cue 0 "${fall[@]}" --stance-airborne-weight 0.2 --lr 2e-4)
  policy_stage "$run/com" "${QUADFX_COM1:-6700}" "${com[@]}" --reward-weight com_height=-20 \
    --init-from "$run/touchdown-policy/policy.safetensors" --critic-warmup 20 --no-export
  policy_stage "$run/com" "${QUADFX_COM_ITERATIONS:-6894}" "${com[@]}" --reward-weight com_height=-50 --no-export
  # The final stage, same run: every gait again (trot 40 %), pronk/pace/bound at 2.5 - 4 Hz up to
  # 1.7 m/s on floors of mu >= 0.5, yaw-rate tracking weighted x3 (0.3: heading on slippery
  # floors). At planar velocity 0.2 that yaw weight bought a lower yaw-rate error with speed
  # (trot 1.0 m/s commanded ran 1.46), so the velocity weight goes to 0.5, then 0.8, with the CoM
  # term raised alongside (-120, -160) to keep its share.
  final=(--level 4 --hold-level --trot-share 0.4 --com-cue 0 --other-gaits-vx-max 1.7 --other-gaits-mu-min 0.5
         --other-gaits-freq-min 2.5 "${fall[@]}" --stance-airborne-weight 0.2 --lr 2e-4 --reward-weight yaw_rate=0.3)
  policy_stage "$run/com" "${QUADFX_FINAL1:-7400}" "${final[@]}" --reward-weight com_height=-50 --no-export
  policy_stage "$run/com" "${QUADFX_FINAL2:-7700}" "${final[@]}" --reward-weight com_height=-120 \
    --reward-weight planar_velocity=0.5 --no-export
  policy_stage "$run/com" "${QUADFX_FINAL3:-8125}" "${final[@]}" --reward-weight com_height=-160 \
    --reward-weight planar_velocity=0.8 --no-export
  # The stages so far rewarded velocity against the caller's command; from here against the
  # command as PolicyCore shapes it (0.5 m/s^2), which the policy sees: the ramp after each
  # resample had paid for running ahead (trot 1.0 m/s ran 1.3).
  policy_stage "$run/com" "${QUADFX_FINAL_ITERATIONS:-9225}" "${final[@]}" --reward-weight com_height=-160 \
    --reward-weight planar_velocity=0.8 --velocity-target shaped --export-dir "$run/com-policy"
  # The heading stage, a new run from the all-gaits policy: a reward on the heading error the
  # controller keeps (the commanded yaw rate integrated against the heading rate from the IMU), a sharper velocity
  # kernel, straight-line commands on 40 % of draws, and the left-right mirror loss (the robot
  # and its gaits are symmetric; the policy before it turned left under a zero command and hardly
  # right under a negative one). The entropy bonus is cut to 0.002: at 0.01 the action noise grew
  # from 0.52 to 0.64 in 300 iterations and falls with it. Its first 700 iterations run with
  # PolicyCore's heading hold in the loop (--heading-gain 1), the next 800 without it; then 625
  # with the yaw-rate reward at 0.8 and its kernel widened to 0.1 (rad/s)^2 (a trot swings the
  # instantaneous rate by +-0.3 - 0.5 rad/s; at 0.3 / 0.05 the policy turned at 0.5 - 0.7 of
  # the command), and the last 600 with the hold in the loop again, as the board runs it.
  heading=("${final[@]}" --reward-weight com_height=-160 --reward-weight planar_velocity=0.8 --velocity-target shaped
           --reward-weight heading=0.5 --vel-sigma 0.1 --straight-share 0.4 --mirror-weight 1.0 --entropy-coef 0.002
           --init-from "$run/com-policy/policy.safetensors" --critic-warmup 30)
  policy_stage "$run/heading" "${QUADFX_HEADING1:-9925}" "${heading[@]}" --heading-gain 1.0 --no-export
  policy_stage "$run/heading" "${QUADFX_HEADING2:-10725}" "${heading[@]}" --no-export
  yaw=(--reward-weight yaw_rate=0.8 --yaw-sigma 0.1)
  policy_stage "$run/heading" "${QUADFX_HEADING3:-11350}" "${heading[@]}" "${yaw[@]}" --no-export
  policy_stage "$run/heading" "${QUADFX_HEADING_ITERATIONS:-11950}" "${heading[@]}" "${yaw[@]}" --heading-gain 1.0 \
    --export-dir "$weights" --codegen-out "$gen" --codegen "$codegen"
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

# 2. Estimator.
estimator_step() {
  from_policy estimator "$weights/estimator.safetensors" "$run/estimator.policy.sha256" \
    "$train" estimator "${estimator_args[@]}" --policy "$weights/policy.safetensors" --out "$run/estimator" \
    --export-dir "$weights" --codegen-out "$gen" --codegen "$codegen"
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
