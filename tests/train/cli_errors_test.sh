#!/usr/bin/env bash
# quadfx-train refuses bad command lines with exit status 2 and a message that names what was
# wrong, and writes nothing. usage: cli_errors_test.sh QUADFX_TRAIN WORK_DIR
set -uo pipefail
train=$1 work=$2
rm -rf "$work" && mkdir -p "$work"
fail=0
expect() {  # expect MESSAGE_REGEX ARGS...: exit 2, stderr+stdout matching the regex
  local want=$1; shift
  "$train" "$@" > "$work/out.txt" 2>&1
  local rc=$?
  if [[ $rc != 2 ]] || ! grep -qE -- "$want" "$work/out.txt"; then
    echo "FAIL: quadfx-train $* -> exit $rc, wanted 2 and /$want/:"; sed 's/^/    /' "$work/out.txt"; fail=1
  fi
}
expect "--envs: Value 0 not in range" policy --envs 0 --out "$work/a"
expect "--hidden: 'abc' is not a layer size" policy --hidden abc --out "$work/a"
expect "--hidden: layer size 0 out of range" policy --hidden 128,0 --out "$work/a"
expect "--lr: 'nan' is not a finite number" policy --lr nan --out "$work/a"
expect "--init-std: '0.5x' is not a finite number" policy --init-std 0.5x --out "$work/a"
expect "--reward-weight 'foo=1': unknown term 'foo'" policy --reward-weight foo=1 --iterations 1 --envs 1 --out "$work/a"
expect "--resume: no .*checkpoint.pt to continue" policy --resume --out "$work/a"
expect "--learner-threads 2 needs a multiple of it as this process's shards" policy --learner-threads 2 --out "$work/a"
expect "--learner-threads 2 needs a multiple of it as this process's shards" policy --learner-threads 2 --shards 3 --envs 255 --out "$work/a"
expect "--com-min: Value -0.2 not in range" policy --com-min -0.2 --out "$work/a"
expect "--odometry-load-loops needs a load floor above 0" policy --odometry-load-loops --odometry-load-floor 0 --iterations 1 --envs 1 --out "$work/a"
expect "--vx: 'inf' is not a finite number" eval --vx inf
expect "--init-from: File does not exist" policy --init-from "$work/none.safetensors" --out "$work/a"
expect "policy checkpoint .* not found" estimator --policy "$work/none.pt" --out "$work/e"
expect "A subcommand is required" 
if [[ -e $work/a || -e $work/e ]]; then echo "FAIL: a refused command line left output in $work"; ls -R "$work"; fail=1; fi
"$train" --help > /dev/null || { echo "FAIL: --help exit status $?"; fail=1; }
exit $fail
