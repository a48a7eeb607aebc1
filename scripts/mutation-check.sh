#!/usr/bin/env bash
# Mutation check of the headline claims: each claim is broken once, in a throw-away git worktree
# of HEAD, and the test that guards it must then fail. Only the targets those tests need are built.
#
#   reward sign     planar-velocity kernel negated        -> train.Reward.* (tests/train/test_reward.cpp)
#   estimator zero  the estimator's output replaced by 0  -> SimClaims.FrictionEstimateSettlesAfterAFloorSwitch
#   table low       the decision table's lookup -> -0.06 m -> SimClaims.AdaptiveSlipsNoMoreThanFixedHeightOnIce
#   tick +20 %      busy work in ControlLoop::run_period  -> target.profile_stages (Cortex-M4 under QEMU)
#
# Each test is first run on the unbroken tree and must pass there (a test that fails anyway
# proves nothing). Exit 0 when every mutation is caught, 1 otherwise, 2 on a setup error.
#
# usage: scripts/mutation-check.sh [--keep] [WORKDIR]   (default WORKDIR: a new temporary folder)
#   --keep   leave WORKDIR (worktree + build trees) for a faster rerun
# Needs what scripts/test.sh installs (host and cortex-m4 toolchains, QEMU). About 10 min on two cores.
set -euo pipefail
keep=0
if [[ "${1:-}" == "--keep" ]]; then keep=1; shift; fi
if [[ "${1:-}" == "-h" || "${1:-}" == "--help" ]]; then sed -n '2,/^set -euo/{/^#/p}' "$0"; exit 0; fi
repo=$(cd "$(dirname "$0")/.." && pwd)
work=${1:-$(mktemp -d /tmp/quadfx-mutation.XXXXXX)}
wt=$work/tree
mkdir -p "$work"
if [[ ! -d $wt ]]; then
  git -C "$repo" worktree add --detach "$wt" HEAD >/dev/null
else  # a kept WORKDIR: move its tree to the repository's HEAD
  git -C "$wt" checkout -q --detach "$(git -C "$repo" rev-parse HEAD)"
fi
cleanup() {
  if [[ $keep == 0 ]]; then
    git -C "$repo" worktree remove --force "$wt" >/dev/null 2>&1 || true
    rm -rf "$work"
  fi
}
trap cleanup EXIT

host=$work/host m4=$work/m4
cmake -S "$wt" --preset host -B "$host" >/dev/null
cmake -S "$wt" --preset cortex-m4 -B "$m4" >/dev/null

# run_guard NAME BUILD_DIR TARGETS REGEX: builds TARGETS and runs the tests matching REGEX;
# returns ctest's status.
run_guard() {
  local dir=$1 targets=$2 regex=$3
  cmake --build "$dir" --target $targets -j2 >"$work/build.log" 2>&1 || { tail -20 "$work/build.log" >&2; return 2; }
  ctest --test-dir "$dir" -R "$regex" --output-on-failure >"$work/ctest.log" 2>&1
}

# mutate FILE PERL_EXPR: applies the edit and refuses when it changed nothing (the code moved).
mutate() {
  local file=$wt/$1 expr=$2
  cp "$file" "$work/saved"
  perl -0pi -e "$expr" "$file"
  if cmp -s "$file" "$work/saved"; then
    echo "mutation-check: the edit of $1 matched nothing (update this script)" >&2
    exit 2
  fi
}
restore() { cp "$work/saved" "$wt/$1"; }

declare -a names=(reward_sign estimator_zero table_low tick_plus_20pct)
declare -A file=(
  [reward_sign]=host_sim/train/src/reward.cpp
  [estimator_zero]=firmware/core/include/quadfx/fw/adaptive_controller.hpp
  [table_low]=firmware/core/include/quadfx/fw/adaptive_controller.hpp
  [tick_plus_20pct]=firmware/app/src/control_loop.cpp)
declare -A edit=(
  [reward_sign]='s/return std::exp\(-e2 \/ c\.sigma_vel\);/return -std::exp(-e2 \/ c.sigma_vel);/'
  [estimator_zero]='s/estimator_\.forward\(est_in_, mu_raw\);/estimator_.forward(est_in_, mu_raw);\n    mu_raw[0] = 0.0f;/'
  [table_low]='s/: Table::lookup\(mu_est_, std::isfinite\(speed\) \? speed : 0\.0f\);/: -0.06f;/'
  [tick_plus_20pct]='s/(const std::uint32_t t_start = now\(\);)/$1\n  for (volatile std::uint32_t i = 0; i < 7500u; i = i + 1u) {}/')
declare -A dir=([reward_sign]=$host [estimator_zero]=$host [table_low]=$host [tick_plus_20pct]=$m4)
declare -A targets=([reward_sign]=quadfx_test_train_reward [estimator_zero]=test_sim_claims
                    [table_low]=test_sim_claims [tick_plus_20pct]=quadfx-profile)
declare -A tests=([reward_sign]='^train\.Reward\.' [estimator_zero]='FrictionEstimateSettles'
                  [table_low]='AdaptiveSlipsNoMoreThanFixedHeight' [tick_plus_20pct]='^target\.profile_stages$')

status=0
for n in "${names[@]}"; do
  printf 'mutation-check: %-16s baseline ... ' "$n"
  if ! run_guard "${dir[$n]}" "${targets[$n]}" "${tests[$n]}"; then
    echo "FAILS unbroken (see $work/ctest.log)"; cat "$work/ctest.log" >&2; keep=1; exit 2
  fi
  printf 'passes; broken ... '
  mutate "${file[$n]}" "${edit[$n]}"
  rc=0
  run_guard "${dir[$n]}" "${targets[$n]}" "${tests[$n]}" || rc=$?
  restore "${file[$n]}"
  if [[ $rc == 2 ]]; then echo "did not build"; status=1
  elif [[ $rc == 0 ]]; then echo "NOT CAUGHT (the tests still pass)"; status=1
  else
    echo "caught: $(grep -E '^[[:space:]]*[0-9]+ - .*\(Failed\)' "$work/ctest.log" | sed 's/^[[:space:]]*[0-9]* - //' | tr '\n' ' ')"
    grep -E 'Expected|Which is|budget|exceeds|ratio|error' "$work/ctest.log" | head -3 | sed 's/^/    /'
  fi
done
exit $status
