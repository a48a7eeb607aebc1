#!/usr/bin/env bash
# The recipe has one home (host_sim/train/recipe.json): quadfx-train's PPO defaults are the
# file's, `quadfx-train policy --stage` runs a stage with the file's options (what
# regenerate-weights.sh runs), and an unknown stage or a malformed recipe is refused.
# usage: recipe_test.sh QUADFX_TRAIN SOURCE_DIR WORK_DIR
set -euo pipefail
train=$1 src=$2 work=$3
recipe=$src/host_sim/train/recipe.json
rm -rf "$work" && mkdir -p "$work"
fail() { echo "FAIL: $*"; exit 1; }

# 1. The compiled-in recipe is the file, and --help shows its Table 4 values as the defaults.
"$train" recipe > "$work/compiled.json"
cmp "$work/compiled.json" "$recipe" || fail "quadfx-train's compiled-in recipe differs from $recipe (rebuild)"
"$train" policy --help > "$work/help.txt"
python3 - "$recipe" "$work/help.txt" <<'PY' || fail "quadfx-train policy --help defaults differ from the recipe"
import json, re, sys
ppo = json.load(open(sys.argv[1]))["ppo"]
text = " ".join(open(sys.argv[2]).read().split())
for opt, key in (("--init-std", "init_std"), ("--lr", "learning_rate"), ("--steps", "steps_per_env"),
                 ("--entropy-coef", "entropy_coef")):
    m = re.search(re.escape(opt) + r" .*?the recipe's, (\S+) in the compiled-in", text)
    if not m or float(m.group(1)) != float(ppo[key]):
        sys.exit(f"{opt}: help says {m.group(1) if m else 'nothing'}, recipe ppo.{key} = {ppo[key]}")
PY

# 2. regenerate-weights.sh runs the recipe's stages, in order, each as quadfx-train policy
#    --stage with the recipe's options.
bin=$(dirname "$train")
bash "$src/host_sim/train/regenerate-weights.sh" --dry-run "$bin" "$work/R" > "$work/stages.txt"
python3 - "$recipe" "$work/stages.txt" "$work/R" "$bin" <<'PY' || fail "regenerate-weights.sh --dry-run and recipe.json disagree"
import json, sys
r = json.load(open(sys.argv[1]))
lines = open(sys.argv[2]).read().splitlines()
run, bin = sys.argv[3], sys.argv[4]
values = dict(r["values"], run=run, weights=f"{run}/weights", generated=f"{run}/generated",
              codegen=f"{bin}/quadfx-codegen")
if len(lines) != len(r["stages"]):
    sys.exit(f"{len(lines)} stages run, {len(r['stages'])} in the recipe")
for line, s in zip(lines, r["stages"]):
    args = []
    for a in r["policy"] + s["args"]:
        for k, v in values.items():
            a = a.replace("{" + k + "}", v)
        args.append(a)
    want = (f"{s['name']}: quadfx-train policy " + " ".join(args) +
            f" --iterations {s['until']} --out {run}/{s['run']} --contact tanh")
    if line != want:
        sys.exit(f"stage {s['name']}:\n  script: {line}\n  recipe: {want}")
PY
QUADFX_STAGE1=300 "$train" policy --list-stages | head -1 | grep -qx "curriculum policy 300 QUADFX_STAGE1" ||
  fail "QUADFX_STAGE1 did not move the first stage's end in --list-stages"
QUADFX_STAGE1=300 "$train" policy --stage curriculum --dry-run | grep -q -- "--iterations 300 " ||
  fail "QUADFX_STAGE1 did not move the first stage's end in --stage"

# 3. --stage runs what it says: a recipe of two small stages in one folder; the first trains
#    to its end with its options, the second resumes from the first's checkpoint with its own,
#    {fall} from the recipe's values or --value, and an option given replaces the stage's.
python3 - "$recipe" "$work/tiny.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
r["policy"] = ["--envs", "8", "--steps", "8", "--checkpoint-every", "1", "--no-export", "--threads", "1"]
r["values"] = {"fall": "13"}
r["stages"] = [
    {"name": "first", "run": "p", "until": 2, "until_env": "QUADFX_TEST_FIRST",
     "args": ["--level", "2", "--hold-level", "--fall-penalty", "{fall}", "--reward-weight", "com_height=-3"]},
    {"name": "second", "run": "p", "until": 3, "until_env": "QUADFX_TEST_SECOND",
     "args": ["--level", "2", "--hold-level", "--fall-penalty", "{fall}", "--vel-sigma", "0.5"]}]
json.dump(r, open(sys.argv[2], "w"))
PY
"$train" policy --recipe "$work/tiny.json" --stage first --run-dir "$work/T" > "$work/first.log" 2>&1 ||
  fail "--stage first: $(cat "$work/first.log")"
"$train" policy --recipe "$work/tiny.json" --stage second --run-dir "$work/T" --value fall=7 --envs 8 \
  > "$work/second.log" 2>&1 || fail "--stage second: $(cat "$work/second.log")"
grep -q "resumed .* at iteration 2" "$work/second.log" || fail "--stage second did not resume: $(cat "$work/second.log")"
python3 - "$work/T/p" <<'PY' || fail "the stages' options did not reach the run"
import csv, json, sys
rows = list(csv.DictReader(open(sys.argv[1] + "/progress.csv")))
cfg = json.load(open(sys.argv[1] + "/train_config.json"))
if [int(r["iteration"]) for r in rows] != [0, 1, 2]:
    sys.exit(f"iterations {[r['iteration'] for r in rows]}, not 0 1 2 (until 2, then 3)")
if any(float(r["level"]) != 2 for r in rows):
    sys.exit(f"levels {[r['level'] for r in rows]}, not the stages' 2")
want = {"envs": 8, "steps_per_env": 8, "fall_penalty": 7.0, "vel_sigma": 0.5, "reward_weights": []}
got = {k: cfg.get(k) for k in want}
if got != want:
    sys.exit(f"second stage's train_config {got}, want {want}")
PY
"$train" policy --recipe "$work/tiny.json" --stage first --run-dir "$work/T2" --dry-run > "$work/dry.txt"
grep -q -- "--fall-penalty 13 --reward-weight com_height=-3 --iterations 2 --out $work/T2/p " "$work/dry.txt" ||
  fail "--dry-run of the first stage: $(cat "$work/dry.txt")"

# --dry-run prints a command that runs as printed: an option given again replaces the stage's
# (one --fall-penalty, one --envs, with the values given), a repeatable one is added to them.
"$train" policy --recipe "$work/tiny.json" --stage first --run-dir "$work/T3" --fall-penalty 5 --envs 4 \
  --reward-weight heading=0.1 --dry-run > "$work/dry2.txt"
read -r -a printed < "$work/dry2.txt"
[[ $(grep -o -- "--fall-penalty [^ ]*" "$work/dry2.txt") == "--fall-penalty 5" ]] || fail "--dry-run with --fall-penalty 5: $(cat "$work/dry2.txt")"
[[ $(grep -o -- "--envs [^ ]*" "$work/dry2.txt") == "--envs 4" ]] || fail "--dry-run with --envs 4: $(cat "$work/dry2.txt")"
[[ $(grep -o -- "--reward-weight [^ ]*" "$work/dry2.txt" | tr '\n' ' ') == "--reward-weight com_height=-3 --reward-weight heading=0.1 " ]] ||
  fail "--dry-run with a second --reward-weight: $(cat "$work/dry2.txt")"
"$train" "${printed[@]:1}" > "$work/printed.log" 2>&1 || fail "the line --dry-run printed does not run: $(cat "$work/printed.log")"
python3 -c 'import json,sys; c=json.load(open(sys.argv[1])); sys.exit(c["envs"] != 4 or c["fall_penalty"] != 5)' \
  "$work/T3/p/train_config.json" || fail "the printed line did not train with --envs 4 --fall-penalty 5"

# time-stages.sh times the stages' own options from the committed policy (two stages, tiny runs;
# gaits, whose own --init-from and --anchor name exports this run never made, runs only when the
# ones given replace them).
QUADFX_ENVS=8 bash "$src/host_sim/train/time-stages.sh" --iterations 3 --only curriculum,gaits "$bin" \
  "$src/weights/policy.safetensors" "$work/times" > "$work/times.txt" 2> "$work/times.err" ||
  fail "time-stages.sh: $(cat "$work/times.err")"
python3 - "$work/times.txt" <<'PY' || fail "time-stages.sh printed: $(cat "$work/times.txt")"
import sys
lines = open(sys.argv[1]).read().splitlines()
rows = [l.split() for l in lines[1:-1]]
if [r[0] for r in rows] != ["curriculum", "gaits"] or not all(float(r[4]) > 0 for r in rows):
    sys.exit("not one timed line per stage asked for")
if not lines[-1].startswith("the stages timed, 2000 iterations: "):
    sys.exit("no total over the two stages (350 + 1650 iterations)")
PY
if bash "$src/host_sim/train/time-stages.sh" --only no-such "$bin" "$src/weights/policy.safetensors" "$work/t2" 2> "$work/t2.err"; then
  fail "time-stages.sh --only no-such accepted"
fi
grep -q "no stage 'no-such'; the stages: curriculum," "$work/t2.err" || fail "$(cat "$work/t2.err")"

# 4. Bad requests: an unknown stage lists the valid ones; a malformed recipe is refused, naming the entry.
if "$train" policy --stage no-such-stage > "$work/err0.txt" 2>&1; then fail "an unknown stage was accepted"; fi
"$train" policy --stage no-such-stage > /dev/null 2>&1 || [[ $? == 2 ]] || fail "an unknown stage: exit status not 2"
grep -q "no such stage .*; the stages: curriculum, all-gaits-level3, " "$work/err0.txt" || fail "$(cat "$work/err0.txt")"
if "$train" policy --stage curriculum --value nokey=1 --dry-run > "$work/err1.txt" 2>&1; then fail "--value nokey=1 accepted"; fi
grep -q "not KEY=VALUE with KEY one of" "$work/err1.txt" || fail "$(cat "$work/err1.txt")"
python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); del r["ppo"]["clip"]; json.dump(r, open(sys.argv[2], "w"))' \
  "$recipe" "$work/no-clip.json"
if "$train" policy --recipe "$work/no-clip.json" --envs 1 --iterations 1 --out "$work/run" > "$work/err.txt" 2>&1; then
  fail "a recipe without ppo.clip was accepted"
fi
grep -q "ppo.clip missing" "$work/err.txt" || fail "no message naming ppo.clip: $(cat "$work/err.txt")"
[[ ! -e $work/run ]] || fail "a refused recipe left $work/run"
python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); r["stages"][1]["until"]=10; json.dump(r, open(sys.argv[2], "w"))' \
  "$recipe" "$work/order.json"
if "$train" policy --recipe "$work/order.json" --list-stages > /dev/null 2> "$work/err2.txt"; then
  fail "stages out of order were accepted"
fi
grep -q "until 10 not above the previous stage's 350" "$work/err2.txt" || fail "$(cat "$work/err2.txt")"
echo "recipe_test: compiled-in recipe = file; --help defaults = its ppo; regenerate-weights.sh runs its stages via --stage; --stage applies them"
