#!/usr/bin/env bash
# quadfx-sim sweep: the in-process sweep, the same grid through GNU parallel and through the
# generated Slurm array script (run task by task without Slurm) give the same rows; a sweep
# resumes (done cells skipped, an unfinished last line re-run); `report` merges rows from all of
# them; --contact refuses a controller without a schedule and a policy trained on the other one.
# usage: test_sweep_parallel.sh QUADFX_SIM WORK_DIR
set -euo pipefail
sim=$1
work=$2
rm -rf "$work"
mkdir -p "$work"
cd "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }

cat > grid.json <<'GRID'
{"controller": "reference", "gait": "trot", "vx": [0.5, 1.0], "combine": ["average", "multiply"],
 "mu": 0.3, "contact": ["tanh", "binary"], "seed": "1-2", "seconds": 3, "skip": 1,
 "args": ["--motor-strength", "0.9:1.1"]}
GRID
cells=16

"$sim" sweep grid.json --out local.jsonl --jobs 2 2> sweep.log
[[ $(wc -l < local.jsonl) -eq $cells ]] || fail "in-process sweep wrote $(wc -l < local.jsonl) rows, not $cells"

"$sim" sweep grid.json --emit-jobs jobs > /dev/null
[[ $(wc -l < jobs/jobs.txt) -eq $cells ]] || fail "jobs.txt has $(wc -l < jobs/jobs.txt) lines, not $cells"
parallel --will-cite -j 2 < jobs/jobs.txt > parallel.jsonl
cmp <(sort local.jsonl) <(sort parallel.jsonl) || fail "GNU parallel's rows differ from the in-process sweep's"

# The Slurm array script, one task after the other (no Slurm here).
tasks=$(sed -n 's/^#SBATCH --array=1-\([0-9]*\)$/\1/p' jobs/sweep.sbatch)
[[ -n "$tasks" ]] || fail "sweep.sbatch has no --array line"
for ((t = 1; t <= tasks; t++)); do SLURM_ARRAY_TASK_ID=$t bash jobs/sweep.sbatch; done
cmp <(sort local.jsonl) <(cat jobs/rows/*.jsonl | sort) || fail "the Slurm tasks' rows differ from the in-process sweep's"

# Resume: nothing to do; an interrupted last line is dropped and that cell runs again.
cp local.jsonl before.jsonl
"$sim" sweep grid.json --out local.jsonl --jobs 2 2> resume.log
grep -q "0 to run" resume.log || fail "a finished sweep ran cells again: $(cat resume.log)"
cmp local.jsonl before.jsonl || fail "a finished sweep changed its rows"
head -c -40 before.jsonl > local.jsonl
"$sim" sweep grid.json --out local.jsonl --jobs 2 2> resume2.log
grep -q "1 to run" resume2.log || fail "an unfinished last row was not run again: $(cat resume2.log)"
cmp <(sort local.jsonl) <(sort before.jsonl) || fail "the resumed sweep's rows differ"

# emit-jobs against a rows file lists only the cells it lacks.
head -n 10 before.jsonl > partial.jsonl
"$sim" sweep grid.json --emit-jobs jobs2 --out partial.jsonl > /dev/null
[[ $(wc -l < jobs2/jobs.txt) -eq $((cells - 10)) ]] || fail "emit-jobs --out listed $(wc -l < jobs2/jobs.txt) cells, not $((cells - 10))"

# report merges the rows wherever they ran (duplicates collapse to one row per cell).
"$sim" report local.jsonl parallel.jsonl jobs/rows --no-series -o rep > report.log 2>&1 || fail "report: $(cat report.log)"
grep -q "from $cells rows ($((2 + tasks)) files" rep/README.md || fail "report did not merge to $cells rows: $(head -c 600 rep/README.md)"
grep -q "Table 5" rep/README.md || fail "report has no Table 5"

# Bad input: clear errors, no rows.
echo '{"gait": "trot", "vx": [], "seconds": 3}' > bad.json
if "$sim" sweep bad.json --out bad.jsonl 2> bad.log; then fail "an empty axis was accepted"; fi
grep -q "'vx'" bad.log || fail "the empty-axis error does not name the key: $(cat bad.log)"
[[ ! -s bad.jsonl ]] || fail "a refused sweep wrote rows"
if "$sim" run --controller stand --contact binary --seconds 1 2> stand.log; then fail "--contact on stand was accepted"; fi
grep -q "no contact schedule" stand.log || fail "stand --contact: $(cat stand.log)"
if "$sim" controllers | grep -q '^policy'; then
  if "$sim" run --controller policy --contact binary --seconds 1 2> pol.log; then
    fail "a tanh-trained policy ran with --contact binary"
  fi
  grep -q "was trained on the tanh schedule" pol.log || fail "policy --contact binary: $(cat pol.log)"
fi
echo "sweep: in-process, GNU parallel and Slurm rows agree ($cells cells); resume, merge and errors checked"
