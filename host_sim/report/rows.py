"""The report's rows: sweep rows files merged by cell, selected by experiment and aggregated
over seeds; the experiments of the report (which grid cells make which table)."""
import gzip
import json
import math
import os
import sys

GAITS = ["trot", "pronk", "bound", "pace"]
MODES = ["average", "multiply"]
# The report's experiments (host_sim/report/paper_grid.json makes their rows).
FIXED_LOW = (-0.05, -0.10)  # the two lower fixed heights: the paper's -0.2 / -0.4 m scaled to the policy's band
T5_SPEEDS = (1.5, 2.0)
T7_SPEEDS, T7_MUS = (1.5, 2.0), (1.0, 0.2, 0.05)
LOW_MUS = (0.1, 0.2, 0.3)
# Policies of Table 5, per schedule: the weights folders (relative to the repository), trained
# with one recipe and budget for both schedules (host_sim/report/train-contact-policies.sh:
# regenerate-weights.sh's first two stages, 725 iterations, seeds 1 and 2). The shipped policy
# (weights/, tanh, the full recipe) has a row of its own, outside the verdict.
POLICY_SEEDS = {"tanh": ["weights/contact/tanh/seed1", "weights/contact/tanh/seed2"],
                "binary": ["weights/contact/binary/seed1", "weights/contact/binary/seed2"]}
SHIPPED_POLICY = "weights"


def fail(msg):
    sys.exit(f"quadfx-sim report: {msg}")


def row_files(paths):
    out = []
    for p in paths:
        if os.path.isdir(p):
            for root, _, files in sorted(os.walk(p)):
                out += [os.path.join(root, f) for f in sorted(files) if f.endswith((".jsonl", ".jsonl.gz"))]
        elif os.path.isfile(p):
            out.append(p)
        else:
            fail(f"{p}: no such file or folder")
    return out


def load_rows(paths):
    """Merged rows by cell; (rows, number of files, conflicting duplicates)."""
    rows, conflicts = {}, 0
    files = row_files(paths)
    for path in files:
        opener = gzip.open if path.endswith(".gz") else open
        with opener(path, "rt") as f:
            data = f.read()
        lines = data.split("\n")
        if lines and lines[-1] != "":
            print(f"quadfx-sim report: {path}: ignoring an unfinished last line", file=sys.stderr)
        for n, line in enumerate(lines[:-1], 1):
            if not line.strip():
                continue
            try:
                row = json.loads(line)
                cell, s = row["cell"], row["summary"]
            except (ValueError, KeyError, TypeError):
                fail(f"{path}:{n}: not a sweep row")
            if cell in rows:
                conflicts += rows[cell]["summary"] != s
                continue
            rows[cell] = row
    return list(rows.values()), len(files), conflicts


class Rows:
    def __init__(self, rows, repo):
        self.repo = os.path.realpath(repo)
        self.rows = [r["summary"] for r in rows]

    def weights(self, s):
        """The weights folder relative to the repository ('' for the compiled-in networks)."""
        w = s.get("weights")
        if not w:
            return ""
        w = os.path.realpath(w)
        return os.path.relpath(w, self.repo) if w.startswith(self.repo + os.sep) or w == self.repo else w

    def same_weights(self, s, folder):
        """True when the row ran the weights `folder` (relative to the repository). A row made in
        another checkout names the folder by that checkout's absolute path: it matches by the
        folder's path from the root (.../weights/contact/tanh/seed1 is weights/contact/tanh/seed1)."""
        w = self.weights(s)
        return w == folder or (os.path.isabs(w) and w.endswith(os.sep + folder))

    def select(self, controller, gait="trot", vx=None, mu=None, combine=None, com=None, contact=None, weights=None):
        out = []
        for s in self.rows:
            if s["controller"] != controller or s["gait"] != gait:
                continue
            if vx is not None and not close(s["commands"]["vx_mps"], vx):
                continue
            if mu is not None and not close(s["ground_mu"], mu):
                continue
            if combine is not None and s["combine"] != combine:
                continue
            if com is not None and not close(s["commands"]["com_height_offset_m"], com):
                continue
            if contact is not None and s.get("contact") != contact:
                continue
            if weights is not None and not self.same_weights(s, weights):
                continue
            if weights is None and controller != "reference" and s.get("weights"):
                continue  # the compiled-in networks unless a folder is asked for
            out.append(s)
        if weights is not None and any(not os.path.isabs(self.weights(s)) for s in out):
            out = [s for s in out if not os.path.isabs(self.weights(s))]  # this checkout's runs first
        # A cell in two grids with different durations: the longest runs only.
        longest = max((s["seconds"] for s in out), default=0)
        return [s for s in out if s["seconds"] == longest]


def close(a, b):
    return abs(float(a) - float(b)) < 1e-6


def mean(xs):
    return sum(xs) / len(xs) if xs else float("nan")


def std(xs):
    if len(xs) < 2:
        return 0.0
    m = mean(xs)
    return math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1))


class Agg:
    """One cell over its seeds: slip pooled over every stance (weighted by stances), the spread
    (std) over seeds of the per-seed figures."""

    def __init__(self, runs):
        self.n = len(runs)
        self.seeds = sorted(int(s["seed"]) for s in runs)
        st = [int(s["stances"]) for s in runs]
        self.slip = sum(s["slip_cm_mean"] * k for s, k in zip(runs, st)) / sum(st) if sum(st) else float("nan")
        self.slip_sd = std([s["slip_cm_mean"] for s in runs if s["stances"]])
        self.speed = mean([s["speed_mps"] for s in runs])
        self.speed_sd = std([s["speed_mps"] for s in runs])
        self.agree = mean([s["contact_agreement"] for s in runs])
        self.agree_sd = std([s["contact_agreement"] for s in runs])
        self.com = mean([s["com_height_change_m"] for s in runs])
        self.height = mean([s["base_height_mean_m"] for s in runs])
        self.falls = sum(int(s["falls"]) for s in runs)


def agg(runs):
    return Agg(runs) if runs else None


def policy_state(repo, folder):
    return os.path.isfile(os.path.join(repo, folder, "policy.safetensors"))


def t7_runs(R, v, mu, mode, which):
    if which == "adaptive":
        return agg(R.select("adaptive", "trot", v, mu, mode))
    return agg(R.select("policy", "trot", v, mu, mode, com=[0.0, *FIXED_LOW][which]))


def t7_label(which):
    return "yes" if which == "adaptive" else f"no ({[0.0, *FIXED_LOW][which]:+.2f})"


def fig7_axes(R, mode):
    """The friction, speed and offset axes of the policy's fixed-height rows of one mode."""
    mus, vs, hs = set(), set(), set()
    for s in R.rows:
        if s["controller"] == "policy" and s["gait"] == "trot" and s["combine"] == mode and not s.get("weights"):
            mus.add(round(s["ground_mu"], 6))
            vs.add(round(s["commands"]["vx_mps"], 6))
            hs.add(round(s["commands"]["com_height_offset_m"], 6))
    return sorted(mus), sorted(vs), sorted(hs)
