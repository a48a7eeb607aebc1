#!/usr/bin/env python3
"""Where a PPO iteration's time goes: runs a few iterations of `quadfx-train policy` per binary and
prints the split of each iteration from its progress.csv.

usage: throughput.py [--iterations N] [--repeats R] [--init-from F] TRAIN_BINARY [TRAIN_BINARY ...]

Each binary trains N iterations (default 12) from --init-from (default weights/policy.safetensors)
with the heading stage's commands, R times (default 2), the binaries taking turns so that load
from elsewhere falls on both alike. The first two iterations of each run are left out (start-up).
Printed per binary: samples/s over the iterations and the mean seconds per iteration of
  collect   the rollout: policy (actor/critic forward, sampling, storage), and the environment
            threads' CPU seconds of physics (Bullet), controller (the board's loop and look-ahead)
            and the rest (measurement, reward, resets), summed over the simulation threads
  learn     the PPO update: forward (passes and losses), backward, optimizer (clip + Adam), kl
Columns a binary's progress.csv lacks (an older build) are shown as '-'. Exit status: 0, or 2 on a
usage error or a failed run. Uses only the Python standard library.
"""
import argparse
import csv
import os
import statistics
import subprocess
import sys
import tempfile

STAGE = ["--envs", "256", "--level", "4", "--hold-level", "--trot-share", "0.4", "--com-cue", "0",
         "--other-gaits-vx-max", "1.7", "--other-gaits-mu-min", "0.5", "--other-gaits-freq-min", "2.5",
         "--fall-penalty", "20", "--stance-airborne-weight", "0.2", "--lr", "2e-4",
         "--reward-weight", "com_height=-160", "--reward-weight", "planar_velocity=0.8", "--no-export"]
COLUMNS = [("collect_s", "collect"), ("policy_s", "  policy"), ("cpu_physics_s", "  physics (cpu)"),
           ("cpu_controller_s", "  controller (cpu)"), ("cpu_reward_s", "  reward etc. (cpu)"),
           ("learn_s", "learn"), ("forward_s", "  forward"), ("backward_s", "  backward"),
           ("optimizer_s", "  optimizer"), ("kl_s", "  kl")]


def iterations_of(binary, init_from, iterations, tmp, tag):
    out = os.path.join(tmp, tag)
    # --init-from counts on from the export's iterations: ask for N more than it holds.
    meta = subprocess.run([sys.executable, "-c", "import json,struct,sys;f=open(sys.argv[1],'rb');"
                           "n=struct.unpack('<Q',f.read(8))[0];print(json.loads(f.read(n))['__metadata__']['iterations'])",
                           init_from], capture_output=True, text=True)
    if meta.returncode != 0:
        print(f"throughput: {init_from}: not an exported policy ({meta.stderr.strip()})", file=sys.stderr)
        sys.exit(2)
    done = int(meta.stdout)
    cmd = [binary, "policy", *STAGE, "--init-from", init_from, "--iterations", str(done + iterations), "--out", out]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        print(f"throughput: {' '.join(cmd)} failed ({proc.returncode}): {proc.stderr.strip()[-500:]}", file=sys.stderr)
        sys.exit(2)
    with open(os.path.join(out, "progress.csv"), newline="") as f:
        return list(csv.DictReader(f))[2:]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], epilog=__doc__.split("\n\n", 1)[1],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("binaries", nargs="+", help="quadfx-train executables to compare")
    ap.add_argument("--iterations", type=int, default=12)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--init-from", default="weights/policy.safetensors")
    a = ap.parse_args()
    if a.iterations < 3 or a.repeats < 1:
        print("throughput: --iterations must be at least 3 and --repeats at least 1", file=sys.stderr)
        sys.exit(2)
    for b in a.binaries:
        if not (os.path.isfile(b) and os.access(b, os.X_OK)):
            print(f"throughput: {b} is not an executable", file=sys.stderr)
            sys.exit(2)
    rows = {b: [] for b in a.binaries}
    with tempfile.TemporaryDirectory(prefix="quadfx-throughput-") as tmp:
        for r in range(a.repeats):
            for k, b in enumerate(a.binaries):
                print(f"throughput: run {r + 1}/{a.repeats} of {b}", file=sys.stderr, flush=True)
                rows[b] += iterations_of(b, a.init_from, a.iterations, tmp, f"{k}-{r}")
    header = "| s per iteration | " + " | ".join(os.path.basename(os.path.dirname(b)) + "/" + os.path.basename(b)
                                                 for b in a.binaries) + " |"
    print(header)
    print("|---|" + "---|" * len(a.binaries))
    for key, name in COLUMNS:
        cells = []
        for b in a.binaries:
            vals = [float(x[key]) for x in rows[b] if x.get(key) not in (None, "")]
            cells.append(f"{statistics.mean(vals):.3f}" if vals else "-")
        print(f"| {name} | " + " | ".join(cells) + " |")
    cells = []
    for b in a.binaries:
        total = sum(float(x["collect_s"]) + float(x["learn_s"]) for x in rows[b])
        cells.append(f"{256 * 24 * len(rows[b]) / total:,.0f}")
    print("| samples/s | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
