#!/usr/bin/env bash
# 2 MPI ranks train what one process with the run's envs reducing as 2 shards (--shards 2)
# trains, bit for bit: the same progress.csv (timing columns aside) and the same checkpoint
# tensors, after a first run and after a --resume.
#   policy:    2 ranks x 128 envs against 256 envs; 3 iterations, resume to 4; then a 1-rank MPI
#              job against the plain single process, and a launcher's processes without --mpi refused.
#   estimator: 2 ranks x 4 envs against 8 envs; 2 epochs, resume to 3, and the same export.
#   threads:   no MPI: one process's 2 shards on 2 learner threads (--learner-threads 2) against
#              the same shards on one; 3 iterations, resume to 4 (MPIEXEC is not used).
# usage: mpi_shards_test.sh policy|estimator|threads QUADFX_TRAIN MPIEXEC WORK_DIR [POLICY_FILE (estimator)]
set -euo pipefail
mode=$1 train=$2 mpiexec=$3 work=$4
rm -rf "$work" && mkdir -p "$work"
mpi=("$mpiexec" --oversubscribe --bind-to none)
[[ $(id -u) == 0 ]] && mpi+=(--allow-run-as-root)

# progress.csv without the wall-time columns (names ending in _s, and steps_per_s).
figures() { python3 -c '
import csv, sys
rows = list(csv.reader(open(sys.argv[1])))
keep = [i for i, c in enumerate(rows[0]) if not c.endswith("_s")]
for r in rows: print(",".join(r[i] if i < len(r) else "" for i in keep))' "$1"; }
same() {  # same DIR_A DIR_B WHAT
  if ! diff <(figures "$1/progress.csv") <(figures "$2/progress.csv") > "$work/diff.txt"; then
    echo "FAIL: $3: progress.csv differs:"; head -20 "$work/diff.txt"; exit 1
  fi
  same_tensors "$1/checkpoint.pt" "$2/checkpoint.pt" || { echo "FAIL: $3: checkpoints differ"; exit 1; }
}
# Every tensor of two checkpoints (model, Adam moments, normalisers, RNG) byte for byte; as a
# set, since LibTorch names the optimiser's entries by address.
same_tensors() { python3 -c '
import sys, zipfile
blobs = [sorted(z.read(n) for n in z.namelist() if "/data/" in n) for z in map(zipfile.ZipFile, sys.argv[1:])]
sys.exit(blobs[0] != blobs[1] or not blobs[0])' "$1" "$2"; }

if [[ $mode == threads ]]; then
  args=(--envs 64 --steps 8 --checkpoint-every 100 --no-export --seed 3 --shards 2 --threads 2)
  "$train" policy "${args[@]}" --iterations 3 --out "$work/one" > /dev/null
  "$train" policy "${args[@]}" --iterations 3 --learner-threads 2 --out "$work/two" > /dev/null
  same "$work/one" "$work/two" "2 shards on 2 learner threads against 1"
  "$train" policy "${args[@]}" --iterations 4 --resume --out "$work/one" > /dev/null
  "$train" policy "${args[@]}" --iterations 4 --learner-threads 2 --resume --out "$work/two" > /dev/null
  same "$work/one" "$work/two" "after --resume"
  echo "mpi_shards_test: threads: 2 learner threads = 1 bit for bit (3 iterations, resume to 4)"
  exit 0
fi
if [[ $mode == estimator ]]; then
  args=(--policy "$5" --envs 8 --rounds 1 --seconds 4 --seq-len 50 --seed 3 --checkpoint-every 1)
  "$train" estimator "${args[@]}" --epochs 2 --shards 2 --threads 2 --out "$work/one" > "$work/one.log"
  "${mpi[@]}" -np 2 "$train" estimator --mpi "${args[@]}" --epochs 2 --threads 1 --out "$work/two" > "$work/two.log"
  grep -q "2 shards (one per MPI rank" "$work/two.log"
  [[ $(wc -l < "$work/two/progress.csv") == 3 ]] || { echo "FAIL: the ranks wrote $(wc -l < "$work/two/progress.csv") lines"; exit 1; }
  same "$work/one" "$work/two" "estimator: 2 ranks x 4 envs against 1 process x 8 envs (--shards 2)"
  cp "$work/one/checkpoint.pt" "$work/two-epochs.pt"
  "$train" estimator "${args[@]}" --epochs 3 --shards 2 --threads 2 --resume --out "$work/one" > /dev/null
  "${mpi[@]}" -np 2 "$train" estimator --mpi "${args[@]}" --epochs 3 --threads 1 --resume --out "$work/two" > "$work/resume.log"
  grep -q "resumed .* at epoch 2" "$work/resume.log"
  [[ $(wc -l < "$work/two/progress.csv") == 4 ]] || { echo "FAIL: after --resume $(wc -l < "$work/two/progress.csv") lines"; exit 1; }
  same "$work/one" "$work/two" "estimator: after --resume"
  cmp "$work/one/export/estimator.safetensors" "$work/two/export/estimator.safetensors" ||
    { echo "FAIL: estimator: the exports differ"; exit 1; }
  # The reduction order matters: 2 shards do not reproduce the single-process sums bit for bit.
  "$train" estimator "${args[@]}" --epochs 2 --threads 2 --out "$work/plain" > /dev/null
  if same_tensors "$work/plain/checkpoint.pt" "$work/two-epochs.pt"; then
    echo "FAIL: estimator: 2 shards gave the single-process network bit for bit (is the sharded path used?)"; exit 1
  fi
  echo "mpi_shards_test: estimator: 2 ranks = --shards 2 bit for bit (2 epochs, resume to 3, export)"
  exit 0
fi
[[ $mode == policy ]] || { echo "mpi_shards_test.sh: mode '$mode' is not policy, estimator or threads" >&2; exit 2; }
args=(--envs 256 --steps 8 --checkpoint-every 100 --no-export --seed 3)

"$train" policy "${args[@]}" --iterations 3 --shards 2 --threads 2 --out "$work/one" > "$work/one.log"
"${mpi[@]}" -np 2 "$train" policy --mpi "${args[@]}" --iterations 3 --threads 1 --out "$work/two" > "$work/two.log"
grep -q "2 shards (one per MPI rank" "$work/two.log"
[[ $(wc -l < "$work/two/progress.csv") == 4 ]] || { echo "FAIL: the ranks wrote $(wc -l < "$work/two/progress.csv") lines"; exit 1; }
same "$work/one" "$work/two" "2 ranks x 128 envs against 1 process x 256 envs (--shards 2)"
"$train" policy "${args[@]}" --iterations 4 --shards 2 --threads 2 --resume --out "$work/one" > /dev/null
"${mpi[@]}" -np 2 "$train" policy --mpi "${args[@]}" --iterations 4 --threads 1 --resume --out "$work/two" > "$work/resume.log"
grep -q "resumed .* at iteration 3" "$work/resume.log"
same "$work/one" "$work/two" "after --resume"

# The reduction order matters (the test would not see a wrong one otherwise): 2 shards do not
# reproduce the single-process sums bit for bit ...
"$train" policy "${args[@]}" --iterations 3 --threads 2 --out "$work/plain" > /dev/null
if diff -q <(figures "$work/plain/progress.csv") <(figures "$work/two/progress.csv" | head -4) > /dev/null; then
  echo "FAIL: 2 shards gave the single-process figures bit for bit (is the sharded path used?)"; exit 1
fi
# ... and a 1-rank job is the single process.
"${mpi[@]}" -np 1 "$train" policy --mpi "${args[@]}" --iterations 3 --threads 2 --out "$work/rank1" > /dev/null
same "$work/plain" "$work/rank1" "1 MPI rank against the single process"
# A launcher's processes without --mpi are refused (they would all write the same run).
if "${mpi[@]}" -np 2 "$train" policy "${args[@]}" --iterations 1 --out "$work/refused" > "$work/refused.log" 2>&1; then
  echo "FAIL: 2 processes without --mpi ran"; exit 1
fi
grep -q "add --mpi" "$work/refused.log"
echo "mpi_shards_test: 2 ranks = --shards 2 bit for bit (3 iterations, resume to 4); 1 rank = single process"
