#!/usr/bin/env python3
"""Measures the controller's targets through the firmware loop, prints the table, and exits 1
when any target is missed.

Every figure comes from `quadfx-sim run` (the firmware's controllers with the compiled-in
fixed-point networks; `--float` only for the float comparison), one process per seed, 20 s,
the first 2 s skipped, motor strength drawn per seed in 0.9 .. 1.1 (as in training; without any
randomisation every seed would be the same run), `multiply` friction (mu is the Coulomb
coefficient) unless a row says otherwise. Trot runs at 3 Hz (2.5 Hz for the estimator rows).

Groups of targets (`--only` takes scenario-key prefixes, e.g. `com_,head_`):
  com_    CoM height: offsets -0.10 .. +0.03 m, trot 0.5 / 1.0 / 1.5 m/s on mu 1.0 and 0.3: the mean
          base height moves by the offset (against the same speed and floor at offset 0) within
          1.5 cm, no falls
  head_   zero yaw command, world frame: trot 0.5 / 1.0 / 1.5 / 2.0 and -1.0 m/s on mu 0.1 / 0.2 /
          0.3 / 1.0: heading drift <= 5 deg on mu >= 0.3 and <= 10 deg on mu 0.1 - 0.2, lateral
          drift <= 0.5 m (1.0 m on mu <= 0.2), progress 90 - 110 % of the commanded distance, in
          every run, no falls; the same (10 deg, 0.5 m) for pace, bound and pronk from the gait_
          runs; speed: trot 1.0 / 1.5 / 2.0 within 7 %, -1.0 within 0.15 (mu 1.0 runs)
  gait_   pace, bound, pronk at 1.0 and 1.5 m/s and 2.5 / 3 / 4 Hz on mu 1.0, trot 1.0 m/s at 2 / 3 /
          4 Hz: no falls, speed >= 80 % of the command, contact agreement >= 0.90 (trot 0.93),
          touchdown lag (measured touchdown after the schedule's nearest, negative when early)
          mean within 10 ms for every foot (its touchdowns over the seeds) and 95 % of the
          touchdowns within 25 ms (the worst seed's)
  yaw_    trot 1.0 m/s with +-0.2 / +-0.4 / +-0.8 rad/s on mu 1.0 and 0.3: mean yaw rate within 15 %
          (mu 1.0) / 25 % (mu 0.3) of the command, +w and -w within 10 % of each other in
          magnitude; zero command (head_ runs at 1.0 m/s): mean yaw rate within 0.01 rad/s
  speed_  trot 3 Hz: 0.3 m/s within 0.1, 2.5 m/s at least 2.3
  track_  trot 1.5 / 2.0 m/s at least 1.35 / 1.8 with no falls; lateral 0.3 m/s within 0.1; fixed
          point against float within 3 %
  ada_    adaptive against the same policy at fixed nominal height, trot 1.5 and 2.0 m/s on mu
          0.1 / 0.2 / 0.3: the base drops by at least 80 % of the offset the table chose, slip at
          least 20 % lower, speed at least 95 % of the fixed-height run; on mu 1.0 neither slip nor
          speed worse than fixed height by more than 3 %
  est_    estimator, trot 1.0 m/s: mean estimate after 4 s within 0.1 of mu 0.1 - 1.0 and every
          seed within 0.15; the same within 0.15 with --latency 2 (estl_) and with sensor noise
          (estn_)
  switch_ floor switches both ways (1.0 <-> 0.2, 0.9 <-> 0.15, 0.5 <-> 0.1) at 5.013 s, not a
          multiple of the policy period: the estimate settles (within 0.1 of the new floor, 0.15
          above 0.7) within 1.5 s in every seed

    host_sim/train/measure_targets.py --sim build/host/bin/quadfx-sim --json targets.json
    host_sim/train/measure_targets.py --first-seed 101 --seeds 100     # held-out seeds

Seeds 1 - 10 are the targets' seeds; choices in the training recipe are made on seeds 11 - 100;
seeds from 101 on are held out. Exit status: 0 all targets met, 1 a target missed, 2 a usage or
run error. Uses only the Python standard library.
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
EST_SKIP_S = 4.0  # the estimator rows: the mean after 4 s
MOTOR_STRENGTH = "0.9:1.1"
# Sensor noise of the est_ rows with noise (std; quadfx-sim's --gyro-noise etc.).
NOISE = ["--gyro-noise", "0.05", "--gravity-noise", "0.02", "--joint-noise", "0.005", "--joint-vel-noise", "0.3"]
COM_OFFSETS = [-0.10, -0.06, -0.03, 0.0, 0.03]
COM_SPEEDS = [0.5, 1.0, 1.5]
EST_MUS = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0]
HEAD_SPEEDS = [0.5, 1.0, 1.5, 2.0, -1.0]
HEAD_MUS = [0.1, 0.2, 0.3, 1.0]
YAW_RATES = [0.2, 0.4, 0.8]
SWITCH_T = 5.013  # s: not a multiple of the 20 ms policy period
SWITCHES = [(1.0, 0.2), (0.2, 1.0), (0.9, 0.15), (0.15, 0.9), (0.5, 0.1), (0.1, 0.5)]


def run(sim, args, seed, seconds, out, skip=SKIP_S):
    """One seed: the summary, and the time series when `out` is given."""
    extra = ["--out", out] if out else []
    summary = run_summary(sim, [*args, "--seed", str(seed), "--seconds", f"{seconds:g}", "--skip", f"{skip:g}",
                                "--motor-strength", MOTOR_STRENGTH, *extra])
    rows = None
    if out:
        with open(os.path.join(out, "timeseries.csv"), newline="") as f:
            rows = list(csv.DictReader(f))
    return summary, rows


def settle_s(rows, t_switch, ok):
    """Seconds after t_switch from which ok(estimate) holds to the end (None: never)."""
    settled_at = None
    for r in rows:
        t = float(r["t_s"])
        if t <= t_switch:
            continue
        if ok(float(r["friction_estimate"])):
            if settled_at is None:
                settled_at = t
        else:
            settled_at = None
    return None if settled_at is None else settled_at - t_switch


class Scenario:
    def __init__(self, args, seconds, series=False, skip=SKIP_S):
        self.args, self.seconds, self.series, self.skip = args, seconds, series, skip
        self.runs = []  # (seed, summary, rows)

    def mean(self, key):
        return sum(s[key] for _, s, _ in self.runs) / len(self.runs)

    def mean_of(self, fn):
        return sum(fn(s) for _, s, _ in self.runs) / len(self.runs)

    def worst(self, key, fn=max):
        return fn(s[key] for _, s, _ in self.runs)

    def falls(self):
        return sum(int(s["falls"]) for _, s, _ in self.runs)

    def rms(self, key):
        return math.sqrt(sum(s[key] ** 2 for _, s, _ in self.runs) / len(self.runs))


def scenarios(T):
    pol = ["--controller", "policy", "--combine", "multiply", "--gait", "trot"]
    ada = ["--controller", "adaptive", "--combine", "multiply", "--gait", "trot"]
    sc = {}
    for mu in (1.0, 0.3):
        for v in COM_SPEEDS:
            for h in COM_OFFSETS:
                sc[f"com_{mu}_{v}_{h:+.2f}"] = Scenario(
                    pol + ["--vx", f"{v}", "--freq", "3", "--mu", f"{mu}", "--com-height", f"{h}"], T)
    for mu in HEAD_MUS:
        for v in HEAD_SPEEDS:
            sc[f"head_{mu}_{v}"] = Scenario(pol + ["--vx", f"{v}", "--freq", "3", "--mu", f"{mu}"], T)
    for mu in (1.0, 0.3):
        for w in YAW_RATES:
            for sign in (1, -1):
                sc[f"yaw_{mu}_{sign * w:+.1f}"] = Scenario(
                    pol + ["--vx", "1.0", "--freq", "3", "--mu", f"{mu}", "--wz", f"{sign * w}"], T)
    for g in ("pace", "bound", "pronk"):
        for v in (1.0, 1.5):
            for f in (2.5, 3.0, 4.0):
                sc[f"gait_{g}_{v}_{f}"] = Scenario(
                    ["--controller", "policy", "--combine", "multiply", "--gait", g, "--vx", f"{v}", "--freq", f"{f}"], T)
    for f in (2.0, 3.0, 4.0):
        sc[f"gait_trot_1.0_{f}"] = Scenario(pol + ["--vx", "1.0", "--freq", f"{f}"], T)
    for v in (0.3, 2.5):
        sc[f"speed_{v}"] = Scenario(pol + ["--vx", f"{v}", "--freq", "3"], T)
    sc["track_trot_1.5"] = Scenario(pol + ["--vx", "1.5", "--freq", "3"], T)
    sc["track_trot_1.5_float"] = Scenario(pol + ["--vx", "1.5", "--freq", "3", "--float"], T)
    sc["track_trot_2.0"] = Scenario(pol + ["--vx", "2.0", "--freq", "3"], T)
    sc["track_lateral"] = Scenario(pol + ["--vy", "0.3"], T)
    for v in (1.5, 2.0):
        for mu in (0.1, 0.2, 0.3, 1.0):
            common = ["--vx", f"{v}", "--freq", "3", "--mu", f"{mu}"]
            sc[f"ada_{v}_{mu}_fixed"] = Scenario(pol + common, T)
            sc[f"ada_{v}_{mu}_adaptive"] = Scenario(ada + common, T)
    for mu in EST_MUS:
        common = ada + ["--vx", "1.0", "--freq", "2.5", "--mu", f"{mu}"]
        sc[f"est_{mu}"] = Scenario(common, T, skip=EST_SKIP_S)
        sc[f"estl_{mu}"] = Scenario(common + ["--latency", "2"], T, skip=EST_SKIP_S)
        sc[f"estn_{mu}"] = Scenario(common + NOISE, T, skip=EST_SKIP_S)
    sw = ada + ["--vx", "1.0", "--freq", "2.5"]
    for a, b in SWITCHES:
        sc[f"switch_{a}_{b}"] = Scenario(sw + ["--mu", f"{a}", "--switch", f"{SWITCH_T}:{b}"], 10.0, series=True)
    return sc


def evaluate(sc, n_seeds):
    """The table rows: (group, target, measured, met), for the scenarios that ran."""
    rows = []

    def row(group, target, measured, ok):
        rows.append((group, target, measured, bool(ok)))

    def have(*keys):
        return all(k in sc for k in keys)

    for mu in (1.0, 0.3):
        for v in COM_SPEEDS:
            base = f"com_{mu}_{v}_{0.0:+.2f}"
            if not have(base):
                continue
            h0 = sc[base].mean("base_height_mean_m")
            for h in COM_OFFSETS:
                key = f"com_{mu}_{v}_{h:+.2f}"
                if h == 0.0 or not have(key):
                    continue
                s = sc[key]
                moved = s.mean("base_height_mean_m") - h0
                falls = s.falls() + sc[base].falls()
                row("com", f"CoM {h:+.2f} m, trot {v} m/s, mu {mu}: base moves by the offset within 1.5 cm, no falls",
                    f"moved {100 * moved:+.1f} cm (falls {falls})", abs(moved - h) <= 0.015 and falls == 0)
    def heading_row(name, s, drift_max, lateral_max):
        drift = s.worst("heading_drift_abs_deg")
        lateral = max(abs(x["lateral_drift_m"]) for _, x, _ in s.runs)
        progress = [x["progress_pct"] if x["progress_pct"] is not None else 0.0 for _, x, _ in s.runs]
        row("head", f"heading, {name}: drift <= {drift_max:g} deg, lateral <= {lateral_max:g} m, progress 90 - 110 %",
            f"drift worst {drift:.1f} deg (mean {s.mean('heading_drift_abs_deg'):.1f}), lateral worst {lateral:.2f} m, "
            f"progress {min(progress):.1f} - {max(progress):.1f} %, falls {s.falls()}",
            drift <= drift_max and lateral <= lateral_max and min(progress) >= 90.0 and max(progress) <= 110.0
            and s.falls() == 0)

    for mu in HEAD_MUS:
        for v in HEAD_SPEEDS:
            key = f"head_{mu}_{v}"
            if have(key):
                heading_row(f"trot {v} m/s mu {mu}", sc[key], 5.0 if mu >= 0.3 else 10.0, 0.5 if mu > 0.2 else 1.0)
    for g in ("pace", "bound", "pronk"):
        for v in (1.0, 1.5):
            for f in (2.5, 3.0, 4.0):
                key = f"gait_{g}_{v}_{f}"
                if have(key):
                    heading_row(f"{g} {v} m/s {f:g} Hz mu 1.0", sc[key], 10.0, 0.5)
    for v in (1.0, 1.5, 2.0, -1.0):
        key = f"head_1.0_{v}"
        if have(key):
            s = sc[key]
            speed = s.mean("speed_mps")
            ok = abs(speed - v) <= 0.15 if v < 0 else abs(speed - v) <= 0.07 * v
            row("speed", f"trot {v} m/s mu 1.0: speed (heading frame) within {'0.15' if v < 0 else '7 %'}, no falls",
                f"{speed:.3f} m/s (seeds {s.worst('speed_mps', min):.3f} - {s.worst('speed_mps'):.3f}), falls {s.falls()}",
                ok and s.falls() == 0)

    def mean_yaw_rate(s):
        # the base's yaw change over the window / its length (summary.json)
        return s.mean_of(lambda x: x["yaw_rate_mean_rad_s"])

    for mu in (1.0, 0.3):
        tol = 0.15 if mu >= 1.0 else 0.25
        for w in YAW_RATES:
            pos, neg = f"yaw_{mu}_{w:+.1f}", f"yaw_{mu}_{-w:+.1f}"
            if not have(pos, neg):
                continue
            wp, wn = mean_yaw_rate(sc[pos]), mean_yaw_rate(sc[neg])
            falls = sc[pos].falls() + sc[neg].falls()
            row("yaw", f"yaw +-{w} rad/s, trot 1.0 m/s mu {mu}: within {100 * tol:.0f} % both signs, |+w| and |-w| "
                "within 10 %", f"{wp:+.3f} / {wn:+.3f} rad/s, falls {falls}",
                abs(wp - w) <= tol * w and abs(wn + w) <= tol * w and abs(abs(wp) - abs(wn)) <= 0.1 * max(abs(wp), abs(wn))
                and falls == 0)
        key = f"head_{mu}_1.0"
        if have(key):
            w0 = mean_yaw_rate(sc[key])
            row("yaw", f"yaw 0 rad/s, trot 1.0 m/s mu {mu}: mean yaw rate within 0.01 rad/s", f"{w0:+.4f} rad/s",
                abs(w0) <= 0.01)
    def touchdown(s):
        """Mean lag (signed) over the seeds that touched down, each foot's mean (over its
        touchdowns in every seed: a pair landing early and a pair as late cancel in the mean of
        all four), the worst seed's 95th percentile of |lag| ("within" either way), the text for
        the row, and whether the lag target is met (every foot's mean and the 95th percentile);
        a seed without a touchdown (it fell or never lifted a foot) is named there and fails it."""
        runs = [x for _, x, _ in s.runs if x.get("touchdown_lag_mean_ms") is not None]
        none = len(s.runs) - len(runs)
        if not runs:
            return f"no touchdown in any of {none} seeds", False
        lag = sum(x["touchdown_lag_mean_ms"] for x in runs) / len(runs)
        p95 = max(x["touchdown_lag_abs_p95_ms"] for x in runs)
        feet = []
        for f in range(4):
            n = sum(x["touchdowns_foot"][f] for x in runs)
            feet.append(sum(x["touchdowns_foot"][f] * x["touchdown_lag_foot_mean_ms"][f] for x in runs
                            if x["touchdowns_foot"][f]) / n if n else None)
        feet_text = " / ".join("-" if m is None else f"{m:+.0f}" for m in feet)
        text = f"lag {lag:.1f} ms (feet {feet_text}; 95 % within {p95:.0f}, worst seed)"
        if none:
            text += f", {none} seeds without a touchdown"
        feet_met = all(m is not None and abs(m) <= 10.0 for m in feet)
        return text, none == 0 and feet_met and p95 <= 25.0

    for g in ("pace", "bound", "pronk"):
        for v in (1.0, 1.5):
            for f in (2.5, 3.0, 4.0):
                key = f"gait_{g}_{v}_{f}"
                if not have(key):
                    continue
                s = sc[key]
                speed, agree = s.mean("speed_mps"), s.mean("contact_agreement")
                lag_text, lag_met = touchdown(s)
                row("gait", f"{g} {v} m/s {f:g} Hz: no falls, speed >= {0.8 * v:.2f}, agreement >= 0.90, touchdown lag "
                    "mean within 10 ms (every foot), 95 % within 25 ms",
                    f"{speed:.3f} m/s, agreement {agree:.3f}, {lag_text}, falls {s.falls()}",
                    s.falls() == 0 and speed >= 0.8 * v and agree >= 0.90 and lag_met)
    for f in (2.0, 3.0, 4.0):
        key = f"gait_trot_1.0_{f}"
        if have(key):
            s = sc[key]
            agree = s.mean("contact_agreement")
            lag_text, lag_met = touchdown(s)
            row("gait", f"trot 1.0 m/s {f:g} Hz: agreement >= 0.93, touchdown lag mean within 10 ms (every foot), 95 % within 25 ms",
                f"agreement {agree:.3f}, {lag_text}, falls {s.falls()}",
                agree >= 0.93 and lag_met and s.falls() == 0)
    for v, ok, what in [(0.3, lambda x: abs(x - 0.3) <= 0.1, "within 0.1"), (2.5, lambda x: x >= 2.3, ">= 2.3")]:
        key = f"speed_{v}"
        if have(key):
            s = sc[key]
            speed = s.mean("speed_mps")
            row("speed", f"trot {v} m/s: {what}, no falls", f"{speed:.3f} m/s, falls {s.falls()}",
                ok(speed) and s.falls() == 0)
    for key, need in [("track_trot_1.5", 1.35), ("track_trot_2.0", 1.8)]:
        if have(key):
            s = sc[key]
            row("track", f"trot {key[-3:]} m/s: speed >= {need}, no falls", f"{s.mean('speed_mps'):.3f} m/s, falls {s.falls()}",
                s.mean("speed_mps") >= need and s.falls() == 0)
    if have("track_lateral"):
        s = sc["track_lateral"]
        # mean speed along the commanded (lateral) direction, world frame
        vy = s.mean_of(lambda x: x["progress_m"] / x["evaluated_s"])
        row("track", "lateral 0.3 m/s: mean within 0.1, no falls", f"{vy:.3f} m/s, falls {s.falls()}",
            abs(vy - 0.3) <= 0.1 and s.falls() == 0)
    if have("track_trot_1.5", "track_trot_1.5_float"):
        q, f = sc["track_trot_1.5"], sc["track_trot_1.5_float"]
        dv = abs(q.mean("speed_mps") - f.mean("speed_mps")) / f.mean("speed_mps")
        ds = abs(q.mean("slip_cm_mean") - f.mean("slip_cm_mean")) / f.mean("slip_cm_mean")
        # The two runs of a seed start alike and part within seconds (a 1e-4 action difference
        # grows as any perturbation of a walking robot does), so the gap of the means is mostly
        # seed noise: its standard error over the seed pairs is printed beside it.
        pairs = {seed: x["slip_cm_mean"] for seed, x, _ in f.runs}
        d = [x["slip_cm_mean"] - pairs[seed] for seed, x, _ in q.runs if seed in pairs]
        se = ""
        if len(d) > 1:
            md = sum(d) / len(d)
            sd = math.sqrt(sum((v - md) ** 2 for v in d) / (len(d) - 1))
            se = f" (+- {100 * sd / math.sqrt(len(d)) / f.mean('slip_cm_mean'):.2f} % standard error over {len(d)} seed pairs)"
        row("track", "fixed point vs float (trot 1.5): speed and slip within 3 %",
            f"speed {100 * dv:.2f} %, slip {100 * ds:.2f} %{se}", dv <= 0.03 and ds <= 0.03)
    for v in (1.5, 2.0):
        for mu in (0.1, 0.2, 0.3, 1.0):
            a_key, f_key = f"ada_{v}_{mu}_adaptive", f"ada_{v}_{mu}_fixed"
            if not have(a_key, f_key):
                continue
            a, b = sc[a_key], sc[f_key]
            sa, sb = a.mean("slip_cm_mean"), b.mean("slip_cm_mean")
            va, vb = a.mean("speed_mps"), b.mean("speed_mps")
            chosen = -a.mean("com_height_change_m")
            drop = b.mean("base_height_mean_m") - a.mean("base_height_mean_m")
            gain = (sb - sa) / sb if sb > 0 else float("nan")
            measured = (f"slip {sa:.2f} vs {sb:.2f} cm ({100 * gain:+.1f} % lower), speed {va:.3f} vs {vb:.3f}, "
                        f"table offset {-chosen:+.3f} m, base {-drop:+.3f} m, falls {a.falls()} / {b.falls()}")
            falls_ok = a.falls() == 0 and b.falls() == 0
            if mu < 1.0:
                row("ada", f"adaptive vs fixed, trot {v} m/s mu {mu}: base drops >= 80 % of the table's offset, "
                    "slip >= 20 % lower, speed >= 95 %", measured,
                    falls_ok and chosen > 0.0 and drop >= 0.8 * chosen and gain >= 0.20 and va >= 0.95 * vb)
            else:
                row("ada", f"adaptive vs fixed, trot {v} m/s mu {mu}: slip and speed within 3 % of fixed", measured,
                    falls_ok and sa <= 1.03 * sb and va >= 0.97 * vb)
    for prefix, tol, what in [("est", 0.10, ""), ("estl", 0.15, ", --latency 2"), ("estn", 0.15, ", sensor noise")]:
        for mu in EST_MUS:
            key = f"{prefix}_{mu}"
            if not have(key):
                continue
            s = sc[key]
            est = s.mean("friction_estimate_mean")
            lo, hi = s.worst("friction_estimate_mean", min), s.worst("friction_estimate_mean", max)
            upright = s.falls() == 0
            seed_tol = tol + 0.05
            row("est", f"estimate after 4 s, mu {mu}{what}: mean within {tol:g}, every seed within {seed_tol:g}",
                f"{est:.3f} (seeds {lo:.2f} - {hi:.2f}, falls {s.falls()})",
                upright and abs(est - mu) <= tol and max(abs(lo - mu), abs(hi - mu)) <= seed_tol)
    for a, b in SWITCHES:
        key = f"switch_{a}_{b}"
        if not have(key):
            continue
        s = sc[key]
        band = 0.15 if b > 0.7 else 0.1
        times = [settle_s(r, SWITCH_T, lambda e: abs(e - b) <= band) for _, _, r in s.runs]
        settled = sum(1 for t in times if t is not None and t <= 1.5)
        worst = None if any(t is None for t in times) else max(times)
        row("switch", f"switch {a} -> {b} at {SWITCH_T:g} s: within {band:g} of {b} from 1.5 s on, every seed",
            f"{settled} of {len(times)} within 1.5 s, worst {'never' if worst is None else f'{worst:.2f} s'}, "
            f"falls {s.falls()}", worst is not None and worst <= 1.5 and s.falls() == 0)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 epilog=__doc__.split("\n\n", 1)[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sim", default="build/host/bin/quadfx-sim", help="quadfx-sim executable")
    ap.add_argument("--seeds", type=int, default=10, help="seeds per scenario (default 10)")
    ap.add_argument("--first-seed", type=int, default=1, help="seeds --first-seed .. --first-seed + --seeds - 1 "
                    "(targets: 1; recipe choices: 11 - 100; held out: 101 on)")
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per run (switch rows: 10)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="simulator processes at a time")
    ap.add_argument("--json", help="also write the rows as JSON here")
    ap.add_argument("--only", help="comma-separated scenario-key prefixes (com_, head_, gait_, yaw_, speed_, track_, "
                    "ada_, est, switch_); rows whose scenarios did not run are left out")
    ap.add_argument("--weights", help="weights folder for the runs (with --float: the float networks there)")
    ap.add_argument("--float", action="store_true", help="every run in float instead of the generated fixed point")
    args = ap.parse_args()
    require_executable(args.sim, "measure_targets")
    if args.weights and not os.path.isdir(args.weights):
        print(f"measure_targets: --weights {args.weights}: not a folder", file=sys.stderr)
        sys.exit(2)
    if args.seeds < 1 or args.first_seed < 0 or args.jobs < 1:
        print("measure_targets: --seeds and --jobs must be at least 1, --first-seed at least 0", file=sys.stderr)
        sys.exit(2)
    sc = scenarios(args.seconds)
    for s in sc.values():
        if args.weights:
            s.args = s.args + ["--weights", args.weights]
        if args.float and "--float" not in s.args:
            s.args = s.args + ["--float"]
    if args.only:
        prefixes = [p for p in args.only.split(",") if p]
        sc = {k: v for k, v in sc.items() if any(k.startswith(p) for p in prefixes)}
        if not sc:
            print(f"measure_targets: --only {args.only}: no scenario matches", file=sys.stderr)
            sys.exit(2)

    skip = max(s.skip for s in sc.values())
    if not args.seconds > skip:
        print(f"measure_targets: --seconds {args.seconds:g}: the runs selected skip their first {skip:g} s, so "
              f"--seconds must be above {skip:g}", file=sys.stderr)
        sys.exit(2)
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    with tempfile.TemporaryDirectory(prefix="quadfx-targets-") as tmp, cf.ThreadPoolExecutor(args.jobs) as pool:
        futs = {}
        for key, s in sc.items():
            for seed in seeds:
                out = os.path.join(tmp, f"{key}-{seed}") if s.series else None
                futs[pool.submit(run, args.sim, s.args, seed, min(s.seconds, args.seconds), out, s.skip)] = (s, seed)
        done = 0
        for fut in cf.as_completed(futs):
            s, seed = futs[fut]
            try:
                summary, rows = fut.result()
            except RuntimeError as e:
                print(f"measure_targets: {e}", file=sys.stderr)
                sys.exit(2)
            s.runs.append((seed, summary, rows))
            done += 1
            if done % 20 == 0 or done == len(futs):
                print(f"measure_targets: {done}/{len(futs)} runs", file=sys.stderr, flush=True)

    rows = evaluate(sc, args.seeds)
    which = (f"seeds {args.first_seed} - {args.first_seed + args.seeds - 1}")
    arithmetic = "float" if args.float else "fixed point unless noted"
    print(f"| target ({which}, {args.seconds:g} s, {arithmetic}) | measured | |")
    print("|---|---|---|")
    for _, target, measured, ok in rows:
        print(f"| {target} | {measured} | {'met' if ok else '**missed**'} |")
    missed = [r for r in rows if not r[3]]
    print(f"\nmeasure_targets: {len(rows) - len(missed)} of {len(rows)} targets met ({which})")
    if args.json:
        data = {"seeds": list(seeds), "seconds": args.seconds,
                "rows": [{"group": g, "target": t, "measured": m, "met": ok} for g, t, m, ok in rows]}
        write_atomic(args.json, lambda f: f.write(json.dumps(data, indent=2) + "\n"))
    sys.exit(1 if missed else 0)


if __name__ == "__main__":
    main()
