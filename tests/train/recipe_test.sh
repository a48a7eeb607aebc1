#!/usr/bin/env bash
# The recipe has one home (host_sim/train/recipe.json): quadfx-train's PPO defaults are the
# file's, regenerate-weights.sh runs exactly the file's stages, and a malformed recipe is refused.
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

# 2. regenerate-weights.sh runs the recipe's stages, in order, with the recipe's options.
bash "$src/host_sim/train/regenerate-weights.sh" --dry-run /no-bin "$work/R" > "$work/stages.txt"
python3 - "$recipe" "$work/stages.txt" "$work/R" <<'PY' || fail "regenerate-weights.sh --dry-run and recipe.json disagree"
import json, sys
r = json.load(open(sys.argv[1]))
lines = open(sys.argv[2]).read().splitlines()
run = sys.argv[3]
if len(lines) != len(r["stages"]):
    sys.exit(f"{len(lines)} stages run, {len(r['stages'])} in the recipe")
for line, s in zip(lines, r["stages"]):
    args = [a.replace("{run}", run).replace("{fall}", "20") for a in r["policy"] + s["args"]]
    want = (f"{s['name']}: quadfx-train policy --iterations {s['until']} " + " ".join(args) +
            f" --contact tanh --out {run}/{s['run']}")
    if "{weights}" in want:  # the last stage: the script's WEIGHTS_DIR, GENERATED_DIR and codegen
        want = want.replace("{weights}", f"{run}/weights").replace("{generated}", f"{run}/generated")
        want = want.replace("{codegen}", "/no-bin/quadfx-codegen")
    if line != want:
        sys.exit(f"stage {s['name']}:\n  script: {line}\n  recipe: {want}")
PY
QUADFX_STAGE1=300 bash "$src/host_sim/train/regenerate-weights.sh" --dry-run /no-bin "$work/R" > "$work/moved.txt"
head -1 "$work/moved.txt" | grep -q -- "--iterations 300 " || fail "QUADFX_STAGE1 did not move the first stage's end"

# 3. A malformed recipe is refused, naming the entry.
python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); del r["ppo"]["clip"]; json.dump(r, open(sys.argv[2], "w"))' \
  "$recipe" "$work/no-clip.json"
if "$train" policy --recipe "$work/no-clip.json" --envs 1 --iterations 1 --out "$work/run" > "$work/err.txt" 2>&1; then
  fail "a recipe without ppo.clip was accepted"
fi
grep -q "ppo.clip missing" "$work/err.txt" || fail "no message naming ppo.clip: $(cat "$work/err.txt")"
[[ ! -e $work/run ]] || fail "a refused recipe left $work/run"
python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); r["stages"][1]["until"]=10; json.dump(r, open(sys.argv[2], "w"))' \
  "$recipe" "$work/order.json"
if python3 "$src/host_sim/train/recipe.py" "$work/order.json" stages > /dev/null 2> "$work/err2.txt"; then
  fail "stages out of order were accepted"
fi
grep -q "until 10 not above the previous stage's 350" "$work/err2.txt" || fail "$(cat "$work/err2.txt")"
echo "recipe_test: compiled-in recipe = file; --help defaults = its ppo; regenerate-weights.sh runs its stages"
