#!/usr/bin/env python3
"""Measures the training issue's targets through the firmware loop and prints the table.

Every figure comes from `quadfx-sim run` (the firmware's controllers with the compiled-in
fixed-point networks, `--float` only for the float comparison), one process per seed, 20 s,
the first 2 s skipped, motor strength drawn per seed in 0.9 .. 1.1 (as in training; without
any randomisation every seed would be the same run). Speeds, slip, falls and contact agreement come from summary.json; mean
yaw rate, lateral speed, the friction estimate and its settling time after a floor switch from
timeseries.csv of the same runs. Trot runs at 3 Hz (2.5 Hz for the estimator scenarios); pronk,
pace and bound at 4 Hz, the top of the 3-4 Hz band they were trained on (the gait frequency is a
command; the issue does not fix it).

    host_sim/train/measure_targets.py --sim build/host/bin/quadfx-sim \\
        --json host_sim/train/results/targets.json

Exit status 0 whether or not targets are met (the table says which); 2 on a usage or run error.
Uses only the Python standard library.
"""
import argparse
import concurrent.futures as cf
import csv
import json
import math
import os
import sys
import tempfile

from simrun import require_executable, run_summary, write_atomic

SKIP_S = 2.0
# Motor strength drawn per run (each joint, as in training): without any randomisation quadfx-sim
# is deterministic and every seed would be the same run.
MOTOR_STRENGTH = "0.9:1.1"


def run(sim, args, seed, seconds, out):
    summary = run_summary(sim, [*args, "--seed", str(seed), "--seconds", f"{seconds:g}", "--skip", f"{SKIP_S:g}",
                                "--motor-strength", MOTOR_STRENGTH, "--out", out])
    with open(os.path.join(out, "timeseries.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    return summary, rows


def mean_col(rows, col, t0=SKIP_S, t1=None):
    vals = [float(r[col]) for r in rows if float(r["t_s"]) >= t0 and (t1 is None or float(r["t_s"]) < t1)]
    return sum(vals) / len(vals) if vals else float("nan")


def settle_s(rows, t_switch, ok):
    """Seconds after t_switch from which ok(estimate) holds to the end (None: never)."""
    after = [(float(r["t_s"]), float(r["friction_estimate"])) for r in rows if float(r["t_s"]) > t_switch]
    settled_at = None
    for t, est in after:
        if ok(est):
            if settled_at is None:
                settled_at = t
        else:
            settled_at = None
    return None if settled_at is None else settled_at - t_switch


class Scenario:
    def __init__(self, name, args, seconds=20.0):
        self.name, self.args, self.seconds = name, args, seconds
        self.runs = []  # (summary, rows) per seed

    def pooled(self, key):
        return sum(s[key] for s, _ in self.runs) / len(self.runs)

    def falls(self):
        return sum(int(s["falls"]) for s, _ in self.runs)

    def col(self, col, t0=SKIP_S, t1=None):
        """Mean over the runs that have samples in [t0, t1) (a run that fell earlier has none)."""
        means = [m for m in (mean_col(r, col, t0, t1) for _, r in self.runs) if not math.isnan(m)]
        return sum(means) / len(means) if means else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sim", default="build/host/bin/quadfx-sim", help="quadfx-sim executable")
    ap.add_argument("--seeds", type=int, default=5, help="seeds per scenario")
    ap.add_argument("--first-seed", type=int, default=1,
                    help="seeds --first-seed .. --first-seed + --seeds - 1 (the targets: 1; e.g. 11 with --seeds 100 "
                    "for a held-out check of choices made on seeds 1 - 5)")
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per run")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="simulator processes at a time")
    ap.add_argument("--json", help="also write the figures as JSON here")
    ap.add_argument("--only", help="comma-separated scenario prefixes to run (e.g. est_,switch_,low_); "
                    "rows whose scenarios were not run are left out")
    ap.add_argument("--weights", help="weights folder for the runs (with --float: the float networks there, e.g. a "
                    "retrained estimator before codegen and rebuild)")
    ap.add_argument("--float", action="store_true", help="every run in float instead of the generated fixed point")
    args = ap.parse_args()
    require_executable(args.sim, "measure_targets")
    if args.weights and not os.path.isdir(args.weights):
        sys.exit(f"measure_targets: --weights {args.weights}: not a folder")
    if args.seeds < 1 or args.first_seed < 0:
        sys.exit("measure_targets: --seeds must be at least 1 and --first-seed at least 0")
    T = args.seconds
    pol = ["--controller", "policy", "--combine", "multiply"]
    ada = ["--controller", "adaptive", "--combine", "multiply"]
    sc = {
        "trot_1.5": Scenario("trot 1.5 m/s (3 Hz)", pol + ["--gait", "trot", "--vx", "1.5", "--freq", "3"], T),
        "trot_1.5_float": Scenario("trot 1.5 m/s, float", pol + ["--gait", "trot", "--vx", "1.5", "--freq", "3", "--float"], T),
        "trot_2.0": Scenario("trot 2.0 m/s (3 Hz)", pol + ["--gait", "trot", "--vx", "2.0", "--freq", "3"], T),
        "bound_1.5": Scenario("bound 1.5 m/s (4 Hz)", pol + ["--gait", "bound", "--vx", "1.5", "--freq", "4"], T),
        "pronk_1.5": Scenario("pronk 1.5 m/s (4 Hz)", pol + ["--gait", "pronk", "--vx", "1.5", "--freq", "4"], T),
        "pace_1.5": Scenario("pace 1.5 m/s (4 Hz)", pol + ["--gait", "pace", "--vx", "1.5", "--freq", "4"], T),
        "yaw": Scenario("trot 0.5 m/s + yaw 0.5 rad/s", pol + ["--gait", "trot", "--vx", "0.5", "--wz", "0.5"], T),
        "lateral": Scenario("trot lateral 0.3 m/s", pol + ["--gait", "trot", "--vy", "0.3"], T),
        "low_fixed": Scenario("mu 0.25, fixed height", pol + ["--gait", "trot", "--vx", "1.5", "--freq", "3", "--mu", "0.25"], T),
        "low_adaptive": Scenario("mu 0.25, adaptive", ada + ["--gait", "trot", "--vx", "1.5", "--freq", "3", "--mu", "0.25"], T),
        "switch_down": Scenario("switch 1.0 -> 0.2 at 5 s", ada + ["--vx", "1.0", "--freq", "2.5", "--mu", "1.0", "--switch", "5:0.2"], 10.0),
        "switch_up": Scenario("switch 0.2 -> 1.0 at 5 s", ada + ["--vx", "1.0", "--freq", "2.5", "--mu", "0.2", "--switch", "5:1.0"], 10.0),
    }
    est_mus = [0.1, 0.2, 0.3, 0.5, 0.8, 1.0]
    for mu in est_mus:
        sc[f"est_{mu}"] = Scenario(f"estimate, mu {mu}", ada + ["--vx", "1.0", "--freq", "2.5", "--mu", f"{mu}"], T)

    for s in sc.values():
        if args.weights:
            s.args = s.args + ["--weights", args.weights]
        if args.float and "--float" not in s.args:
            s.args = s.args + ["--float"]

    if args.only:
        prefixes = [p for p in args.only.split(",") if p]
        sc = {k: v for k, v in sc.items() if any(k.startswith(p) for p in prefixes)}
        if not sc:
            sys.exit(f"measure_targets: --only {args.only}: no scenario matches")

    with tempfile.TemporaryDirectory(prefix="quadfx-targets-") as tmp, cf.ThreadPoolExecutor(args.jobs) as pool:
        seeds = range(args.first_seed, args.first_seed + args.seeds)
        futs = {pool.submit(run, args.sim, s.args, seed, s.seconds, os.path.join(tmp, f"{key}-{seed}")): s
                for key, s in sc.items() for seed in seeds}
        done = 0
        for fut in cf.as_completed(futs):
            try:
                futs[fut].runs.append(fut.result())
            except RuntimeError as e:
                sys.exit(f"measure_targets: {e}")
            done += 1
            if done % 10 == 0 or done == len(futs):
                print(f"measure_targets: {done}/{len(futs)} runs", file=sys.stderr, flush=True)

    lines = []
    figures = {}

    def row(target, measured, ok):
        lines.append(f"| {target} | {measured} | {'met' if ok else '**missed**'} |")
        figures[target] = {"measured": measured, "met": bool(ok)}

    def have(*keys):
        return all(k in sc for k in keys)

    for key, need in [("trot_1.5", 1.35), ("trot_2.0", 1.8)]:
        if not have(key):
            continue
        s = sc[key]
        row(f"{s.name}: speed >= {need}, no falls",
            f"{s.pooled('speed_mps'):.3f} m/s, falls {s.falls()}/{args.seeds}",
            s.pooled("speed_mps") >= need and s.falls() == 0)
    for key, need in [("bound_1.5", 1.2), ("pronk_1.5", 1.0), ("pace_1.5", 0.6)]:
        if not have(key):
            continue
        s = sc[key]
        agree = s.pooled("contact_agreement")
        row(f"{s.name}: speed >= {need}, no falls, agreement >= 0.90",
            f"{s.pooled('speed_mps'):.3f} m/s, falls {s.falls()}/{args.seeds}, agreement {agree:.3f}",
            s.pooled("speed_mps") >= need and s.falls() == 0 and agree >= 0.90)
    if have("trot_1.5"):
        s = sc["trot_1.5"]
        row("trot 1.5 m/s contact agreement (tanh) >= 0.90", f"{s.pooled('contact_agreement'):.3f}",
            s.pooled("contact_agreement") >= 0.90)
    if have("yaw"):
        s = sc["yaw"]
        wz = s.col("wz_rad_s")
        row("yaw 0.5 rad/s tracked within 0.1", f"mean {wz:.3f} rad/s, falls {s.falls()}",
            abs(wz - 0.5) <= 0.1 and s.falls() == 0)
    if have("lateral"):
        s = sc["lateral"]
        vy = s.col("vy_mps")
        row("lateral 0.3 m/s tracked within 0.1", f"mean {vy:.3f} m/s, falls {s.falls()}",
            abs(vy - 0.3) <= 0.1 and s.falls() == 0)
    if have("trot_1.5", "trot_1.5_float"):
        q, f = sc["trot_1.5"], sc["trot_1.5_float"]
        dv = abs(q.pooled("speed_mps") - f.pooled("speed_mps")) / f.pooled("speed_mps")
        ds = abs(q.pooled("slip_cm_mean") - f.pooled("slip_cm_mean")) / f.pooled("slip_cm_mean")
        row("fixed point vs float (trot 1.5): speed and slip within 3%",
            f"speed {q.pooled('speed_mps'):.4f} vs {f.pooled('speed_mps'):.4f} ({100 * dv:.2f}%), "
            f"slip {q.pooled('slip_cm_mean'):.4f} vs {f.pooled('slip_cm_mean'):.4f} cm ({100 * ds:.2f}%)",
            dv <= 0.03 and ds <= 0.03)
    for mu in est_mus:
        if not have(f"est_{mu}"):
            continue
        s = sc[f"est_{mu}"]
        est = s.col("friction_estimate")
        # A fall ends a run: its estimate (averaged over the samples before it) does not count.
        upright = s.falls() == 0
        if mu <= 0.3:
            row(f"estimate after 2 s, mu {mu}: within 0.1", f"{est:.3f} (falls {s.falls()})",
                upright and abs(est - mu) <= 0.1)
        elif mu >= 0.8:
            row(f"estimate after 2 s, mu {mu}: >= 0.5", f"{est:.3f} (falls {s.falls()})", upright and est >= 0.5)
        else:
            row(f"estimate after 2 s, mu {mu} (no target)", f"{est:.3f} (falls {s.falls()})", True)
    for key, mu_after, ok in [("switch_down", 0.2, lambda e: abs(e - 0.2) <= 0.1), ("switch_up", 1.0, lambda e: e >= 0.5)]:
        if not have(key):
            continue
        s = sc[key]
        times = [settle_s(r, 5.0, ok) for _, r in s.runs]
        worst = None if any(t is None for t in times) else max(times)
        shown = ", ".join("never" if t is None else f"{t:.2f}" for t in sorted(times, key=lambda t: 99 if t is None else t))
        if len(times) > 10:
            settled = sum(1 for t in times if t is not None and t <= 1.5)
            shown = f"within 1.5 s in {settled} of {len(times)}, falls {s.falls()}"
        row(f"{s.name}: settles within 1.5 s", f"worst {'never' if worst is None else f'{worst:.2f} s'} ({shown})",
            worst is not None and worst <= 1.5)
    if have("low_adaptive", "low_fixed"):
        a, b = sc["low_adaptive"], sc["low_fixed"]
        sa, sb = a.pooled("slip_cm_mean"), b.pooled("slip_cm_mean")
        gain = (sb - sa) / sb if sb > 0 else float("nan")
        row("adaptive vs fixed, mu 0.25 trot 1.5: slip >= 10% lower, speed >= 1.35",
            f"slip {sa:.3f} vs {sb:.3f} cm ({100 * gain:+.1f}% lower), speed {a.pooled('speed_mps'):.3f} vs "
            f"{b.pooled('speed_mps'):.3f}, falls {a.falls()} vs {b.falls()}, CoM offset {a.col('com_height_offset_m'):+.3f} m",
            gain >= 0.10 and a.pooled("speed_mps") >= 1.35 and a.falls() == 0)

    which = f"{args.seeds} seeds" if args.first_seed == 1 else f"seeds {args.first_seed} - {args.first_seed + args.seeds - 1}"
    print(f"| target ({which}, {T:g} s, fixed point unless noted) | measured | |")
    print("|---|---|---|")
    print("\n".join(lines))
    if args.json:
        write_atomic(args.json, lambda f: f.write(json.dumps(figures, indent=2) + "\n"))


if __name__ == "__main__":
    main()
