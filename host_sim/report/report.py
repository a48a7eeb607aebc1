#!/usr/bin/python3
"""quadfx-sim report: the paper's Tables 5-7 and Figures 4-8 from sweep rows, beside the paper.

usage: quadfx-sim report RESULTS... -o DIR [--no-series] [--codegen EXE] [--repo ROOT]

RESULTS are rows files (JSON lines, optionally .gz) or folders holding them (every *.jsonl and
*.jsonl.gz below), from `quadfx-sim sweep`, GNU parallel or Slurm tasks: they are merged by cell
(the same cell twice is one row; two different rows for one cell are counted and the first is
kept). Writes DIR/README.md, the PNGs, DIR/decision_table_{multiply,average}.json (derived from
the Figure 7 grid) and, with --codegen, DIR/generated/<mode>/quadfx/weights/decision_table.hpp. Figures 5 and 6
are time series: the report runs those few cells itself (`--sim`, given by quadfx-sim) unless
--no-series. Uses the standard library and matplotlib.
"""
import argparse
import csv
import gzip
import json
import math
import os
import shutil
import subprocess
import statistics
import sys
import tempfile

import matplotlib

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "train"))
from sweep_decision_table import format_table_json  # noqa: E402  (the codegen spec's layout, one writer)

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

GAITS = ["trot", "pronk", "bound", "pace"]
MODES = ["average", "multiply"]
PNG_META = {"Software": None}  # byte-reproducible PNGs (no version string)

# The paper's figures (../shared/paper/SUMMARY.md).
PAPER_T5 = {  # gait: (1.5 binary, 1.5 tanh, 2.0 binary, 2.0 tanh)
    "trot": (0.9217, 0.9583, 0.8915, 0.9247), "pronk": (0.8697, 0.9474, 0.8642, 0.9362),
    "bound": (0.9371, 0.9457, 0.9230, 0.9436), "pace": (0.9335, 0.9482, 0.9257, 0.9376)}
PAPER_T6 = {  # (gait, adaptive): (CoM change m, slip cm, slip std, speed)
    ("trot", True): (-0.061, 0.308, 0.015, 1.428), ("trot", False): (0, 0.343, 0.081, 1.455),
    ("bound", True): (-0.119, 0.342, 0.032, 1.372), ("bound", False): (0, 0.354, 0.040, 1.219),
    ("pronk", True): (-0.271, 0.423, 0.051, 1.116), ("pronk", False): (0, 0.627, 0.046, 0.898),
    ("pace", True): (-0.301, 0.450, 0.004, 0.683), ("pace", False): (0, 0.545, 0.062, 0.467)}
# Table 7: (v, mu, which) -> (CoM change, slip, slip std, speed); which: "adaptive", 0, 1, 2
# (0: nominal, 1 and 2: the paper's -0.2 and -0.4 m, ours the two lower fixed heights).
PAPER_T7 = {}
for _v, _mu, _rows in [
        (1.5, 1.0, [(-0.0311, 0.290, 0.0004, 1.4900), (0, 0.316, 0.05, 1.5039), (-0.2, 0.295, 0.06, 1.3973), (-0.4, 0.286, 0.04, 1.3539)]),
        (1.5, 0.2, [(-0.0380, 0.312, 0.004, 1.5020), (0, 0.327, 0.06, 1.5481), (-0.2, 0.304, 0.05, 1.4367), (-0.4, 0.291, 0.03, 1.3727)]),
        (1.5, 0.05, [(-0.0610, 0.308, 0.005, 1.4284), (0, 0.343, 0.08, 1.4550), (-0.2, 0.313, 0.05, 1.4108), (-0.4, 0.296, 0.04, 1.3340)]),
        (2.0, 1.0, [(-0.0836, 0.396, 0.0001, 1.9040), (0, 0.410, 0.051, 1.9639), (-0.2, 0.388, 0.037, 1.8358), (-0.4, 0.378, 0.055, 1.7922)]),
        (2.0, 0.2, [(-0.1616, 0.430, 0.006, 2.0600), (0, 0.424, 0.051, 1.9966), (-0.2, 0.401, 0.045, 1.8815), (-0.4, 0.384, 0.040, 1.8137)]),
        (2.0, 0.05, [(-0.2750, 0.239, 0.002, 1.7300), (0, 0.441, 0.089, 1.8718), (-0.2, 0.411, 0.049, 1.7193), (-0.4, 0.389, 0.0116, 1.4957)])]:
    for _k, _r in zip(["adaptive", 0, 1, 2], _rows):
        PAPER_T7[(_v, _mu, _k)] = _r

# The report's experiments (host_sim/report/paper_grid.json makes their rows).
FIXED_LOW = (-0.05, -0.10)  # the two lower fixed heights: the paper's -0.2 / -0.4 m scaled to the policy's band
T5_SPEEDS = (1.5, 2.0)
T7_SPEEDS, T7_MUS = (1.5, 2.0), (1.0, 0.2, 0.05)
LOW_MUS = (0.1, 0.2, 0.3)
# Policies of Table 5, per schedule: the weights folders (relative to the repository), trained
# with one recipe and budget for both schedules (host_sim/report/train-contact-policies.sh:
# regenerate-weights.sh's first two stages, 725 iterations, seeds 1 and 2). The shipped policy
# (weights/, tanh, 9,225 iterations of the full recipe) has a row of its own, outside the verdict.
POLICY_SEEDS = {"tanh": ["weights/contact/tanh/seed1", "weights/contact/tanh/seed2"],
                "binary": ["weights/contact/binary/seed1", "weights/contact/binary/seed2"]}
SHIPPED_POLICY = "weights"
MIN_SPEED_RATIO = 0.95


def fail(msg):
    sys.exit(f"quadfx-sim report: {msg}")


# ------------------------------------------------------------------------------------------ rows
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
            if weights is not None and self.weights(s) != weights:
                continue
            if weights is None and controller != "reference" and s.get("weights"):
                continue  # the compiled-in networks unless a folder is asked for
            out.append(s)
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


# ------------------------------------------------------------------------------------ formatting
def f(v, d=3):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{d}f}"


def pm(v, sd, d=3):
    return f"{f(v, d)} ± {f(sd, d)}"


def table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out) + "\n"


def savefig(fig, path):
    fig.savefig(path, dpi=90, metadata=PNG_META)
    plt.close(fig)


# ---------------------------------------------------------------------------------------- tables
def policy_state(repo, folder):
    return os.path.isfile(os.path.join(repo, folder, "policy.safetensors"))


def table5(R, mode, repo, verdict):
    head = ["controller", "gait", "1.5 binary (paper)", "1.5 tanh (paper)", "2.0 binary (paper)", "2.0 tanh (paper)"]
    rows = []
    for gait in GAITS:
        p = PAPER_T5[gait]
        cells = []
        for i, (v, sched) in enumerate([(1.5, "binary"), (1.5, "tanh"), (2.0, "binary"), (2.0, "tanh")]):
            a = agg(R.select("reference", gait, v, 1.0, mode, contact=sched))
            cells.append(f"{pm(a.agree, a.agree_sd) if a else 'no rows'} ({p[i]:.4f})" + (f", {a.falls} falls" if a and a.falls else ""))
            if a:
                verdict.setdefault(("reference", mode), {})[(gait, v, sched)] = a
        rows.append(["reference gait (no learning)", gait] + cells)
    policies = [("tanh", SHIPPED_POLICY, False)] + [(sched, folder, True) for sched in ["tanh", "binary"]
                                                   for folder in POLICY_SEEDS[sched]]
    for sched, folder, compared in policies:
        label = (f"policy, {sched} schedule, {folder}" if compared else
                 f"shipped policy ({sched} schedule, full recipe), {folder}")
        if not policy_state(repo, folder):
            rows.append([label, "all", "not trained yet", "", "", ""])
            continue
        for gait in GAITS:
            cells = []
            for i, (v, s2) in enumerate([(1.5, "binary"), (1.5, "tanh"), (2.0, "binary"), (2.0, "tanh")]):
                if s2 != sched:
                    cells.append("")
                    continue
                a = agg(R.select("policy", gait, v, 1.0, mode, weights=folder))
                cells.append(f"{pm(a.agree, a.agree_sd) if a else 'no rows'} ({PAPER_T5[gait][i]:.4f})" +
                             (f", {a.falls} falls" if a and a.falls else ""))
                if a and compared:
                    verdict.setdefault(("policy", mode), {}).setdefault((gait, v, sched), []).append(a.agree)
            rows.append([label, gait] + cells)
    return table(head, rows)


def slip_cell(a, paper=None):
    if a is None:
        return "no rows"
    s = f"{pm(a.slip, a.slip_sd)}"
    if paper is not None:
        s += f" ({paper[1]:.3f} ± {paper[2]:.3f})"
    return s


def row_cells(a, paper):
    if a is None:
        return ["no rows"] * 5
    pc = lambda i, d: f" ({paper[i]:.{d}f})" if paper else ""  # noqa: E731
    return [f"{a.com:+.4f}{pc(0, 4)}", slip_cell(a, paper), f"{pm(a.speed, a.speed_sd)}{pc(3, 3)}",
            f"{a.height:.4f}", f"{a.falls} / {a.n}"]


def table6(R, mode):
    head = ["adaptive", "gait", "CoM height change, m (paper)", "foot slip, cm (paper)", "speed, m/s (paper)",
            "base height, m", "falls / seeds"]
    rows = []
    for gait in GAITS:
        for adaptive in (True, False):
            a = agg(R.select("adaptive", gait, 1.5, 0.05, mode)) if adaptive else agg(R.select("policy", gait, 1.5, 0.05, mode, com=0.0))
            rows.append(["yes" if adaptive else "no (0)", gait] + row_cells(a, PAPER_T6[(gait, adaptive)]))
    return table(head, rows)


def t7_runs(R, v, mu, mode, which):
    if which == "adaptive":
        return agg(R.select("adaptive", "trot", v, mu, mode))
    return agg(R.select("policy", "trot", v, mu, mode, com=[0.0, *FIXED_LOW][which]))


def t7_label(which):
    return "yes" if which == "adaptive" else f"no ({[0.0, *FIXED_LOW][which]:+.2f})"


def table7(R, mode, mus, paper=True):
    head = ["adaptive (fixed offset)", "v_cmd", "mu", "CoM height change, m" + (" (paper)" if paper else ""),
            "foot slip, cm" + (" (paper)" if paper else ""), "speed, m/s" + (" (paper)" if paper else ""),
            "base height, m", "falls / seeds"]
    rows = []
    for v in T7_SPEEDS:
        for mu in mus:
            for which in ["adaptive", 0, 1, 2]:
                a = t7_runs(R, v, mu, mode, which)
                rows.append([t7_label(which), v, mu] + row_cells(a, PAPER_T7.get((v, mu, which)) if paper else None))
    return table(head, rows)


def headline(R):
    """Table 7 in both combine modes, one line per speed x friction x mode: the README's headline."""
    head = ["v, m/s", "mu", "combine", "adaptive: slip cm, speed m/s (CoM offset m)", "fixed 0",
            f"fixed {FIXED_LOW[0]:+.2f}", f"fixed {FIXED_LOW[1]:+.2f}", "paper slip cm: adaptive / 0 / -0.2 / -0.4"]
    rows = []
    for v in T7_SPEEDS:
        for mu in T7_MUS:
            for mode in MODES:
                cells = []
                for which in ["adaptive", 0, 1, 2]:
                    a = t7_runs(R, v, mu, mode, which)
                    if a is None:
                        cells.append("no rows")
                        continue
                    c = f"{a.slip:.2f}, {a.speed:.2f}" + (f" ({a.com:+.3f})" if which == "adaptive" else "")
                    cells.append(c + (f", {a.falls} falls" if a.falls else ""))
                paper = " / ".join(f"{PAPER_T7[(v, mu, w)][1]:.3f}" for w in ["adaptive", 0, 1, 2])
                rows.append([f"{v:g}", f"{mu:g}", mode] + cells + [paper])
    return table(head, rows)


# -------------------------------------------------------------------------------- decision table
def fig7_axes(R, mode):
    """The friction, speed and offset axes of the policy's fixed-height rows of one mode."""
    mus, vs, hs = set(), set(), set()
    for s in R.rows:
        if s["controller"] == "policy" and s["gait"] == "trot" and s["combine"] == mode and not s.get("weights"):
            mus.add(round(s["ground_mu"], 6))
            vs.add(round(s["commands"]["vx_mps"], 6))
            hs.add(round(s["commands"]["com_height_offset_m"], 6))
    return sorted(mus), sorted(vs), sorted(hs)


def derive_table(R, mode):
    """Per friction x speed cell: the offset with the least pooled slip among those without falls
    that kept >= 95 % of the command; going up in friction the offset may not drop below the one
    chosen for the lower friction when a candidate allows it (monotonic where the data allow).
    No candidate: the fewest falls, then the fastest."""
    mus, vs, hs = fig7_axes(R, mode)
    if len(mus) < 2 or len(hs) < 2:
        return None
    table_rows, notes, slip_nom, slip_best = [], [], {}, {}
    prev = {v: None for v in vs}
    for mu in mus:
        row = []
        for v in vs:
            cands = {h: agg(R.select("policy", "trot", v, mu, mode, com=h)) for h in hs}
            cands = {h: a for h, a in cands.items() if a}
            if not cands:
                row.append(0.0)
                continue
            ok = {h: a for h, a in cands.items() if a.falls == 0 and a.speed >= MIN_SPEED_RATIO * v}
            mono = {h: a for h, a in ok.items() if prev[v] is None or h >= prev[v] - 1e-9}
            if mono:
                h = min(mono, key=lambda k: (mono[k].slip, -k))
            elif ok:
                h = min(ok, key=lambda k: (ok[k].slip, -k))
                notes.append(f"mu {mu:g}, {v:g} m/s: {h:+.2f} m is below the {prev[v]:+.2f} m of the lower friction "
                             "(no candidate at or above it): not monotonic here")
            else:
                h = min(cands, key=lambda k: (cands[k].falls, -cands[k].speed, -k))
                notes.append(f"mu {mu:g}, {v:g} m/s: no offset keeps {MIN_SPEED_RATIO:.0%} of the command without falls: "
                             f"{h:+.2f} m (fewest falls, then fastest)")
            prev[v] = h
            row.append(round(h, 4))
            nominal = min(cands, key=abs)
            slip_nom[(mu, v)] = cands[nominal].slip
            slip_best[(mu, v)] = cands[h].slip
        table_rows.append(row)
    # The decision table's speed axis starts at standstill (nominal height).
    speeds = [0.0] + vs if vs and vs[0] > 0 else vs
    grid = [[0.0] + r if vs and vs[0] > 0 else r for r in table_rows]
    spec = {"name": "decision_table",
            "comment": (f"CoM height offset from the friction estimate and the planar speed, derived by quadfx-sim report "
                        f"from the Figure 7 grid ({mode} floors, policy trotting at fixed offsets {', '.join(f'{h:+g}' for h in hs)} m): "
                        f"per cell the offset with the least foot slip (pooled over seeds) among those without falls that "
                        f"kept {MIN_SPEED_RATIO:g} of the command, monotonic in friction where a candidate allows. "
                        "Rows: friction_axis; columns: speed_axis_mps."),
            "friction_axis": mus, "speed_axis_mps": speeds, "com_height_offset_m": grid}
    return spec, notes, slip_nom, slip_best, hs


def compare_tables(ours, shipped):
    """Markdown: our offsets with the shipped table's beside them where both have the cell."""
    head = ["mu \\ v"] + [f"{v:g}" for v in ours["speed_axis_mps"]]
    rows, same, both = [], 0, 0
    for i, mu in enumerate(ours["friction_axis"]):
        r = [f"{mu:g}"]
        for j, v in enumerate(ours["speed_axis_mps"]):
            o = ours["com_height_offset_m"][i][j]
            s = None
            if mu in shipped["friction_axis"] and v in shipped["speed_axis_mps"]:
                s = shipped["com_height_offset_m"][shipped["friction_axis"].index(mu)][shipped["speed_axis_mps"].index(v)]
            if s is None:
                r.append(f"{o:+.2f}")
            else:
                both += 1
                same += abs(o - s) < 1e-9
                r.append(f"{o:+.2f} ({s:+.2f})")
        rows.append(r)
    return table(head, rows), same, both


# --------------------------------------------------------------------------------------- figures
def fig7(R, mode, derived, out):
    spec, _, slip_nom, slip_best, _ = derived
    mus, vs = spec["friction_axis"], [v for v in spec["speed_axis_mps"] if v > 0]
    fig, ax = plt.subplots(1, 3, figsize=(13, 4))
    grids = [[[spec["com_height_offset_m"][i][spec["speed_axis_mps"].index(v)] for v in vs] for i in range(len(mus))],
             [[slip_nom.get((mu, v), float("nan")) for v in vs] for mu in mus],
             [[slip_best.get((mu, v), float("nan")) for v in vs] for mu in mus]]
    titles = ["chosen CoM height offset, m", "foot slip at the nominal height, cm", "foot slip at the chosen height, cm"]
    for k in range(3):
        im = ax[k].imshow(grids[k], origin="lower", aspect="auto", cmap="viridis")
        ax[k].set_xticks(range(len(vs)), [f"{v:g}" for v in vs])
        ax[k].set_yticks(range(len(mus)), [f"{m:g}" for m in mus])
        ax[k].set_xlabel("commanded speed, m/s")
        ax[k].set_ylabel("ground mu")
        ax[k].set_title(titles[k], fontsize=9)
        for i in range(len(mus)):
            for j in range(len(vs)):
                val = grids[k][i][j]
                if not math.isnan(val):
                    ax[k].text(j, i, f"{val:.2f}", ha="center", va="center", fontsize=7, color="w")
        fig.colorbar(im, ax=ax[k])
    fig.suptitle(f"Figure 7: policy at fixed CoM heights, trot, friction combine mode '{mode}'")
    fig.tight_layout()
    savefig(fig, out)


def fig8(R, mode, out):
    mus, _, _ = fig7_axes(R, mode)
    fig, ax = plt.subplots(1, 3, figsize=(13, 3.8))
    drawn = False
    for v, ls in [(1.5, "-"), (2.0, "--")]:
        for label, sel in [("adaptive", lambda mu: R.select("adaptive", "trot", v, mu, mode)),
                           ("fixed 0", lambda mu: R.select("policy", "trot", v, mu, mode, com=0.0))]:
            xs, series = [], {"speed": [], "slip": [], "height": []}
            for mu in mus:
                runs = sel(mu)
                if not runs:
                    continue
                xs.append(mu)
                series["speed"].append([s["speed_mps"] for s in runs])
                series["slip"].append([s["slip_cm_mean"] for s in runs if s["stances"]] or [float("nan")])
                series["height"].append([s["base_height_mean_m"] for s in runs])
            if not xs:
                continue
            drawn = True
            for k, key in enumerate(["speed", "slip", "height"]):
                m = [mean(x) for x in series[key]]
                sd = [std(x) for x in series[key]]
                line, = ax[k].plot(xs, m, ls, marker="o", ms=3, label=f"{label}, {v:g} m/s")
                ax[k].fill_between(xs, [a - b for a, b in zip(m, sd)], [a + b for a, b in zip(m, sd)],
                                   color=line.get_color(), alpha=0.2)
    for k, t in enumerate(["speed, m/s", "foot slip per stance, cm", "base height, m"]):
        ax[k].set_xscale("log")
        ax[k].set_xlabel("ground mu")
        ax[k].set_title(t, fontsize=9)
    if drawn:
        ax[0].legend(fontsize=7)
    fig.suptitle(f"Figure 8: trot, mean ± std over seeds, friction combine mode '{mode}'")
    fig.tight_layout()
    savefig(fig, out)
    return drawn


def run_series(sim, args, tmp, name):
    """Runs one cell with --out and returns its timeseries rows (None when the run fails)."""
    out = os.path.join(tmp, name)
    proc = subprocess.run([sim, "run", *args, "--out", out, "--keep-going"], capture_output=True, text=True)
    if proc.returncode != 0:
        print(f"quadfx-sim report: {' '.join(args)}: {proc.stderr.strip()}", file=sys.stderr)
        return None
    with open(os.path.join(out, "timeseries.csv"), newline="") as fh:
        return list(csv.DictReader(fh))


def fig5(sim, tmp, out, repo):
    """Desired (schedule) and measured contact of the four feet, 2 s, trot 1.5 m/s, per schedule."""
    cols = [("reference", "tanh", ["--controller", "reference", "--contact", "tanh"]),
            ("reference", "binary", ["--controller", "reference", "--contact", "binary"])]
    for sched in ["tanh", "binary"]:
        folder = POLICY_SEEDS[sched][0]
        if policy_state(repo, folder):
            cols.append((f"policy {folder}", sched, ["--controller", "policy", "--float", "--weights", os.path.join(repo, folder)]))
    common = ["--gait", "trot", "--vx", "1.5", "--freq", "3", "--mu", "1", "--combine", "average", "--seconds", "6"]
    fig, ax = plt.subplots(len(cols), 1, figsize=(10, 2.2 * len(cols)), squeeze=False)
    for k, (who, sched, a) in enumerate(cols):
        rows = run_series(sim, a + common, tmp, f"fig5-{k}")
        axk = ax[k][0]
        axk.set_title(f"{who}, {sched} schedule (trot 1.5 m/s, mu 1.0, friction combine mode 'average')", fontsize=9)
        if not rows:
            continue
        rows = [r for r in rows if 4.0 <= float(r["t_s"]) < 6.0]
        t = [float(r["t_s"]) for r in rows]
        for i, foot in enumerate(["FL", "FR", "RL", "RR"]):
            axk.plot(t, [i + 0.8 * float(r[f"desired_contact_{foot}"]) for r in rows], color="C0", lw=1)
            axk.fill_between(t, i, [i + 0.8 * float(r[f"contact_{foot}"]) for r in rows], color="C1", alpha=0.35, step="mid")
        axk.set_yticks([0.4, 1.4, 2.4, 3.4], ["FL", "FR", "RL", "RR"])
        axk.set_xlabel("t, s (line: desired contact C; shaded: measured contact, normal force > 1 N)", fontsize=8)
    fig.suptitle("Figure 5: foot contact sequences, binary vs tanh")
    fig.tight_layout()
    savefig(fig, out)


def fig6(sim, tmp, mode, out):
    fig, ax = plt.subplots(3, 4, figsize=(15, 7), sharex=True)
    for j, gait in enumerate(GAITS):
        freq = "3" if gait == "trot" else "4"
        for label, a in [("adaptive", ["--controller", "adaptive"]), ("fixed 0", ["--controller", "policy", "--com-height", "0"])]:
            rows = run_series(sim, a + ["--gait", gait, "--vx", "1.5", "--freq", freq, "--mu", "0.05", "--combine", mode,
                                        "--seconds", "20"], tmp, f"fig6-{mode}-{gait}-{label.replace(' ', '')}")
            if not rows:
                continue
            t = [float(r["t_s"]) for r in rows]
            ax[0][j].plot(t, [float(r["z_m"]) for r in rows], lw=0.8, label=label)
            ax[1][j].plot(t, [float(r["vx_mps"]) for r in rows], lw=0.8, label=label)
            ax[2][j].plot(t, [max(float(r[f"stance_slip_cm_{ft}"]) for ft in ["FL", "FR", "RL", "RR"]) for r in rows],
                          lw=0.6, label=label)
        ax[0][j].set_title(f"{gait}", fontsize=9)
        ax[2][j].set_xlabel("t, s")
    for i, yl in enumerate(["base height, m", "forward speed, m/s", "largest stance slip so far, cm"]):
        ax[i][0].set_ylabel(yl, fontsize=8)
    ax[0][0].legend(fontsize=7)
    fig.suptitle(f"Figure 6: mu 0.05, 1.5 m/s target, four gaits; friction combine mode '{mode}'")
    fig.tight_layout()
    savefig(fig, out)


# -------------------------------------------------------------------------------------- verdicts
def mean_range(xs):
    return f"{statistics.fmean(xs):.3f} ({min(xs):.3f} - {max(xs):.3f})"


def verdict_contact(v5):
    parts = []
    for mode in ["average"]:  # mu 1.0: the modes are the same floor
        ref = v5.get(("reference", mode), {})
        wins, clear, total, lines, falls = 0, 0, 0, [], 0
        for gait in GAITS:
            for v in T5_SPEEDS:
                a, b = ref.get((gait, v, "tanh")), ref.get((gait, v, "binary"))
                if a and b:
                    total += 1
                    wins += a.agree > b.agree
                    # Clear: the difference exceeds the larger of the two spreads over seeds.
                    clear += a.agree - b.agree > max(a.agree_sd, b.agree_sd)
                    falls += a.falls + b.falls
                    lines.append(f"{gait} {v:g}: {a.agree:.3f} ± {a.agree_sd:.3f} vs {b.agree:.3f} ± {b.agree_sd:.3f}")
        if total:
            word = "holds" if clear == total else "holds partly" if clear else "does not hold"
            parts.append(f"reference gait (tanh vs binary, mean ± std over seeds): tanh agrees better in {wins} of "
                         f"{total} gait x speed cells, by more than the spread over seeds in {clear} ({word}; "
                         + "; ".join(lines) + f"; {falls} of the runs fell, their agreement is over the time before the fall)")
        pol = v5.get(("policy", mode), {})
        if not any(k[2] == "binary" for k in pol):
            parts.append("learned policies: no binary-schedule policy is trained yet, so the claim cannot be "
                         "judged for policies")
        else:
            # Per cell: each schedule's training seeds (each the mean over its simulation seeds).
            better, clear, reverse, total, lines = 0, 0, 0, 0, []
            for gait in GAITS:
                for v in T5_SPEEDS:
                    t, b = pol.get((gait, v, "tanh"), []), pol.get((gait, v, "binary"), [])
                    if t and b:
                        total += 1
                        better += statistics.fmean(t) > statistics.fmean(b)
                        clear += min(t) > max(b)
                        reverse += min(b) > max(t)
                        lines.append(f"{gait} {v:g}: {mean_range(t)} vs {mean_range(b)}")
            if total:
                word = "holds" if clear == total else "holds partly" if clear else "does not hold"
                parts.append(f"learned policies (tanh vs binary, one recipe and budget, mean and range over "
                             f"{min(len(x) for x in pol.values())} training seeds): tanh agrees better on average in "
                             f"{better} of {total} cells, every tanh seed above every binary seed in {clear}, every "
                             f"binary seed above every tanh seed in {reverse} ({word}; " + "; ".join(lines) + ")")
    return "Claim 1 (tanh tracks the desired contact sequence better than binary, every gait): " + (
        "; ".join(parts) if parts else "no Table 5 rows") + "."


def verdict_com(R):
    parts = []
    for mode in MODES:
        lower, clear, total, detail = 0, 0, 0, []
        for v in T7_SPEEDS:
            for mu in sorted({0.05, 0.2, *LOW_MUS}):
                nom = t7_runs(R, v, mu, mode, 0)
                if not nom:
                    continue
                for which in (1, 2):
                    low = t7_runs(R, v, mu, mode, which)
                    if low:
                        total += 1
                        ok = low.slip < nom.slip and low.falls <= nom.falls
                        lower += ok
                        clear += ok and nom.slip - low.slip > max(nom.slip_sd, low.slip_sd)
                        detail.append(f"mu {mu:g} {v:g} m/s {[0.0, *FIXED_LOW][which]:+.2f} m: {low.slip:.3f} ± {low.slip_sd:.3f} "
                                      f"vs {nom.slip:.3f} ± {nom.slip_sd:.3f} cm")
        if total:
            word = "holds" if clear == total else "holds partly" if clear else "does not hold"
            parts.append(f"`{mode}`: a lower fixed CoM (policy, trot, mu <= 0.3, 1.5 and 2.0 m/s, pooled slip ± std over "
                         f"seeds) slips less and falls no more in {lower} of {total} cells, by more than the spread in "
                         f"{clear} ({word}; " + "; ".join(detail[:6]) + ("; ..." if len(detail) > 6 else "") + ")")
    heights = [t7_runs(R, 1.5, 1.0, "multiply", w) for w in (0, 1, 2)]
    if all(heights):
        # The body follows when it moves by at least 80 % of each lower offset (the adaptive
        # target's criterion); otherwise the table tests a slippery-floor cue, not a lower body.
        follows = all(heights[0].height - h.height >= 0.8 * -c for h, c in zip(heights[1:], FIXED_LOW))
        parts.append(("the body follows the command (at least 80 % of each offset)" if follows else
                      "the body follows the command only partly (less than 80 % of an offset)")
                     + ": base height on mu 1.0 at 1.5 m/s "
                     + ", ".join(f"{h.height:.4f} m at {c:+.2f}" for h, c in zip(heights, [0.0, *FIXED_LOW]))
                     + ("" if follows else " (the claim needs a policy that lowers its body)"))
    return "Claim 2 (lowering the CoM on low friction lowers foot slip at speed): " + (
        "; ".join(parts) if parts else "no Table 7 rows") + "."


# ------------------------------------------------------------------------------------------ main
def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", nargs="+", help="rows files or folders")
    ap.add_argument("-o", "--out", help="report folder (required unless --headline)")
    ap.add_argument("--headline", action="store_true",
                    help="print the headline table (Table 7, both combine modes) and stop")
    ap.add_argument("--check", metavar="FILE",
                    help="with --headline: exit 1 unless FILE (a README) holds the table verbatim")
    ap.add_argument("--sim", help="quadfx-sim (given by `quadfx-sim report`)")
    ap.add_argument("--no-series", action="store_true", help="leave out Figures 5 and 6 (they run the simulator)")
    ap.add_argument("--codegen", help="quadfx-codegen: emit the derived decision tables' headers into OUT/generated/")
    ap.add_argument("--repo", default=os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")),
                    help="repository root (weights/, host_sim/train/results/)")
    args = ap.parse_args()
    rows, nfiles, conflicts = load_rows(args.results)
    if not rows:
        fail("no rows in " + ", ".join(args.results))
    if args.check and not args.headline:
        fail("--check goes with --headline (it checks a README's headline table)")
    R = Rows(rows, args.repo)
    if args.headline:
        text = headline(R)
        if args.check:
            with open(args.check) as fh:
                if text not in fh.read():
                    print(text, end="")
                    fail(f"{args.check} does not hold the headline table above (made from {', '.join(args.results)})")
            print(f"quadfx-sim report: {args.check} holds the headline table")
        else:
            print(text, end="")
        return
    if not args.out:
        fail("-o/--out is required (the report folder)")
    os.makedirs(args.out, exist_ok=True)
    md, v5 = [], {}
    sections = []

    sections.append("## Table 5: contact agreement, binary vs tanh (mu 1.0: `average` = `multiply`)\n\n"
                    "On mu 1.0 both combine modes give the effective coefficient 1.0, so one table (run `average`) "
                    "stands for both. Fraction of (sample, foot) pairs whose measured contact (normal force > 1 N) "
                    "equals the desired one (C > 0.5), mean ± std over seeds; the paper's figure in brackets (its "
                    "benchmark controller). Trot at 3 Hz, the other gaits at 4 Hz.\n\n" + table5(R, "average", args.repo, v5))
    for mode in MODES:
        sections.append(f"## Table 6: four gaits, mu 0.05, 1.5 m/s (`{mode}`)\n\n"
                        "Foot slip: pooled over every stance of every seed ± std over seeds (the paper's ± in brackets). "
                        "CoM height change: the offset the controller commanded. 'no (0)': the policy at the nominal "
                        "height.\n\n" + table6(R, mode))
    for mode in MODES:
        sections.append(f"## Table 7: trot, speeds x frictions, adaptive vs fixed CoM height (`{mode}`)\n\n"
                        f"Fixed offsets 0, {FIXED_LOW[0]:+.2f} and {FIXED_LOW[1]:+.2f} m stand for the paper's 0, -0.2 and "
                        "-0.4 m (a larger, unnamed robot; this one stands 0.30 m high and its policy was trained on "
                        "-0.10 .. +0.03 m).\n\n" + table7(R, mode, T7_MUS))
    sections.append("## Physically low friction: trot, mu 0.1 - 0.3, `multiply` (beyond the paper)\n\n"
                    "Coulomb coefficients at the foot (the paper's `average` floors never go below an effective 0.5).\n\n"
                    + table7(R, "multiply", LOW_MUS, paper=False))

    figs = []
    # Figure 4: the shipped training run's reward curves (committed by regenerate-weights.sh).
    results_dir = os.path.join(args.repo, "host_sim", "train", "results")
    for run in ["policy", "gaits", "duty", "touchdown", "com"]:
        src = os.path.join(results_dir, f"reward_curves_{run}.png")
        if os.path.isfile(src):
            shutil.copyfile(src, os.path.join(args.out, f"fig4_reward_curves_{run}.png"))
            figs.append(f"![Figure 4, {run} stage](fig4_reward_curves_{run}.png)")
    fig_text = ["## Figure 4: reward curves of the shipped training run\n\n"
                "The runs of `host_sim/train/regenerate-weights.sh` (policy, gaits, duty, touchdown, com), drawn by "
                "`host_sim/train/plot_rewards.py` from each stage's progress.csv (training has no friction combine "
                "mode of its own: its floors are `multiply`).\n\n" + "\n".join(figs) + "\n"]

    if args.sim and not args.no_series:
        with tempfile.TemporaryDirectory(prefix="quadfx-report-") as tmp:
            fig5(args.sim, tmp, os.path.join(args.out, "fig5_contact_sequences.png"), args.repo)
            for mode in MODES:
                fig6(args.sim, tmp, mode, os.path.join(args.out, f"fig6_low_friction_{mode}.png"))
        fig_text.append("## Figure 5: contact sequences, binary vs tanh\n\n![Figure 5](fig5_contact_sequences.png)\n")
        fig_text.append("## Figure 6: four gaits on mu 0.05 over time\n\n" +
                        "\n".join(f"![Figure 6, {m}](fig6_low_friction_{m}.png)" for m in MODES) + "\n")
    else:
        fig_text.append("## Figures 5 and 6\n\nNot drawn (--no-series).\n")

    derived_text = []
    shipped_path = os.path.join(args.repo, "weights", "decision_table.json")
    shipped = json.load(open(shipped_path)) if os.path.isfile(shipped_path) else None
    for mode in MODES:
        d = derive_table(R, mode)
        if d is None:
            derived_text.append(f"## Figure 7 and the decision table (`{mode}`)\n\nNo fixed-height grid rows.\n")
            continue
        spec = d[0]
        path = os.path.join(args.out, f"decision_table_{mode}.json")
        with open(path + ".tmp", "w") as fh:
            fh.write(format_table_json(spec))
        os.replace(path + ".tmp", path)
        fig7(R, mode, d, os.path.join(args.out, f"fig7_grid_{mode}.png"))
        text = (f"## Figure 7 and the decision table (`{mode}`)\n\n![Figure 7, {mode}](fig7_grid_{mode}.png)\n\n"
                f"`decision_table_{mode}.json`: offsets {', '.join(f'{h:+g}' for h in d[4])} m tried.")
        if shipped:
            cmp_md, same, both = compare_tables(spec, shipped)
            text += (f" Derived offset per cell, the shipped `weights/decision_table.json` (multiply floors, "
                     f"host_sim/train/sweep_decision_table.py's rule) in brackets: {same} of {both} shared cells agree.\n\n" + cmp_md)
        if d[1]:
            text += "\n" + "\n".join(f"- {n}" for n in d[1]) + "\n"
        if args.codegen:
            gen = os.path.join(args.out, "generated", mode)
            proc = subprocess.run([args.codegen, "generate", path, "-o", gen], capture_output=True, text=True)
            text += (f"\n`quadfx-codegen generate` emitted `generated/{mode}/quadfx/weights/decision_table.hpp`.\n" if proc.returncode == 0
                     else f"\nquadfx-codegen refused the table: {proc.stderr.strip()}\n")
        derived_text.append(text)
    f8 = []
    for mode in MODES:
        if fig8(R, mode, os.path.join(args.out, f"fig8_friction_{mode}.png")):
            f8.append(f"![Figure 8, {mode}](fig8_friction_{mode}.png)")
    fig_text.append("## Figure 8: motion over friction, mean ± std over seeds\n\n" + ("\n".join(f8) or "No rows.") + "\n")

    head = ["# quadfx against the paper: Tables 5-7, Figures 4-8", "",
            verdict_contact(v5), "", verdict_com(R), "",
            f"Made by `quadfx-sim report` from {len(rows)} rows ({nfiles} files"
            + (f"; {conflicts} cells had two different rows, the first kept" if conflicts else "") + "). "
            "Every figure is labelled with its friction combine mode: `average` is the paper's setting (PhysX's "
            "default, (mu_ground + 1.0) / 2, never below 0.5), `multiply` the Coulomb coefficient. Table 5's "
            "policies live in `weights/contact/<schedule>/seed<N>/`: one recipe and budget for both schedules "
            "(`host_sim/report/train-contact-policies.sh`: the first two stages of the shipped recipe, 725 "
            "iterations, 4.5 M samples, training seeds 1 and 2); a row says \"not trained yet\" until its folder "
            "holds a policy.safetensors. The shipped policy (`weights/`, tanh, 9,225 iterations) is shown beside "
            "them and left out of the verdict.", ""]
    md = head + sections + derived_text + fig_text
    path = os.path.join(args.out, "README.md")
    with open(path + ".tmp", "w") as fh:
        fh.write("\n".join(md))
    os.replace(path + ".tmp", path)
    print(f"quadfx-sim report: wrote {path} ({len(rows)} rows)", file=sys.stderr)


if __name__ == "__main__":
    main()
