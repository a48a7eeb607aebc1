#!/usr/bin/env python3
"""Derives the decision layer's CoM-height table from a sweep in the simulator.

For every (effective friction, forward speed) cell of the table the trained policy trots at a
fixed CoM height offset (`quadfx-sim run --controller policy --com-height H`, `multiply` floor,
several seeds pooled) for every offset of the band. Seeds differ by the motor strength drawn
per run (--motor-strength, as in training) and are paired across offsets. The rule that picks
each column's offsets from those runs (least slip at the rows and along the interpolation
between them, monotone in friction, a charge for leaving the nominal height: minimum gain and
paired significance) is `decision_rule.py`, the one the report uses too; its thresholds are the
options below. The cells where the column's path differs from the cell's own best are printed.
Every run's measured mean base height is in the CSV beside its commanded offset, and the printed
choice gives the drop the body really made.

`--check TABLE` verifies a table's shape without running anything (exit 1 on a violation).

Writes the table JSON (quadfx-codegen's decision-table spec) and a CSV of every run.

    host_sim/train/sweep_decision_table.py --sim build/host/bin/quadfx-sim \\
        --out weights/decision_table.json --csv host_sim/train/results/decision_sweep.csv
    host_sim/train/sweep_decision_table.py --check weights/decision_table.json

Uses only the Python standard library; the runs go through `quadfx-sim sweep` (one row per
seed, --jobs threads, resumable with --rows).
"""
import argparse
import csv
import json
import os
import sys
import tempfile

from decision_rule import Rule, derive, format_table_json, pool_cells, shape_violations
from simrun import require_executable, sweep, write_atomic

DEFAULT_RULE = Rule()


def floats(text):
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got '{text}'")


def sweep_grid(args, speeds):
    """The sweep's grid: trot at every (friction, moving speed, offset), one cell per seed. The
    gait frequency is the sweep's "auto" (trot: 2 Hz up to 0.5 m/s, 2.5 up to 1.0, else 3)."""
    controller = "policy"
    if args.float or args.weights:
        controller = {"name": "policy", "float": True}
        if args.weights:
            controller["weights"] = args.weights
    return {"controller": controller, "gait": "trot", "vx": speeds, "freq": "auto", "com_height": args.offsets,
            "mu": args.mu, "combine": "multiply", "seed": f"{args.seed}-{args.seed + args.seeds - 1}",
            "seconds": args.seconds, "args": ["--motor-strength", args.motor_strength]}


def check_table(path):
    """--check: the table's shape, exit status 1 on a violation."""
    try:
        with open(path) as f:
            spec = json.load(f)
        table, mu, speeds = spec["com_height_offset_m"], spec["friction_axis"], spec["speed_axis_mps"]
    except (OSError, ValueError, KeyError, TypeError) as e:
        sys.exit(f"sweep_decision_table: {path}: cannot read the table ({e})")
    bad = shape_violations(table)
    for i, j, what in bad:
        print(f"{path}: mu {mu[i]:g}, speed {speeds[j]:g} m/s: {what}", file=sys.stderr)
    if bad:
        sys.exit(1)
    print(f"{path}: shape ok ({len(mu)} x {len(speeds)}: at least as low on slipperier floors, nominal standing)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sim", default="build/host/bin/quadfx-sim", help="quadfx-sim executable")
    ap.add_argument("--weights", help="weights folder for --float (default: the compiled-in networks)")
    ap.add_argument("--float", action="store_true", help="float inference (e.g. weights not yet generated)")
    ap.add_argument("--mu", type=floats, default=floats("0.1,0.15,0.2,0.25,0.3,0.4,0.5,1.0"),
                    help="effective friction axis (multiply mode); the table's rows, at the floor's friction. "
                         "From 0.1: the estimator reads a 0.05 floor as about 0.07, so a 0.05 row is reached only "
                         "by interpolation towards the 0.1 row, through the offsets between them")
    ap.add_argument("--speeds", type=floats, default=floats("0,0.5,1.0,1.5,2.0"), help="speed axis, m/s")
    ap.add_argument("--offsets", type=floats,
                    default=floats("-0.10,-0.09,-0.08,-0.07,-0.06,-0.05,-0.04,-0.03,-0.02,-0.01,0,0.01,0.02,0.03"),
                    help="CoM height offsets tried, m (the policy's trained band); write --offsets=-0.1,0 (a leading minus needs the =)")
    ap.add_argument("--seeds", type=int, default=16,
                    help="seeds pooled per run (5 x 10 s gave tables that jumped between neighbouring cells)")
    ap.add_argument("--seed", type=int, default=1, help="first seed")
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per seed")
    ap.add_argument("--max-offset", type=float, default=DEFAULT_RULE.max_offset,
                    help="highest offset the table may choose, m (default 0: the decision layer only lowers the "
                    "CoM; above nominal the policy rolls, |omega_x| 1.7 against 0.5 rad/s at +0.03 m, which the slip "
                    "metric does not see and which throws the estimator off)")
    ap.add_argument("--min-speed-ratio", type=float, default=DEFAULT_RULE.min_speed_ratio, help="speed kept, fraction of the command")
    ap.add_argument("--min-gain", type=float, default=DEFAULT_RULE.min_gain, help="relative slip reduction needed to leave the nominal height")
    ap.add_argument("--min-gain-cm", type=float, default=DEFAULT_RULE.min_gain_cm, help="and absolute slip reduction, cm (noise on grippy floors)")
    ap.add_argument("--z", type=float, default=DEFAULT_RULE.z,
                    help="and the paired per-seed reduction must exceed this many standard errors")
    ap.add_argument("--motor-strength", default="0.9:1.1",
                    help="motor strength range MIN:MAX drawn per seed (as in training; without it every seed is the same run)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="runs at a time (the sweep's threads)")
    ap.add_argument("--rows", help="the sweep's rows file (JSON lines), kept and resumed from (default: a temporary file)")
    ap.add_argument("--from-csv", help="no simulation: choose the table from a previous sweep's CSV "
                    "(reproduces a committed table from its runs)")
    ap.add_argument("--check", metavar="TABLE", help="only verify TABLE's shape (exit 1 on a violation)")
    ap.add_argument("--out", help="decision table JSON to write (required unless --check)")
    ap.add_argument("--csv", help="CSV of every run")
    args = ap.parse_args()
    if args.check:
        check_table(args.check)
        return
    if not args.out:
        ap.error("--out is required (or --check TABLE)")

    if not args.from_csv:
        require_executable(args.sim, "sweep_decision_table")
    if sorted(args.mu) != args.mu or sorted(args.speeds) != args.speeds:
        sys.exit("sweep_decision_table: --mu and --speeds must be increasing")
    if args.seeds < 1 or args.jobs < 1:
        sys.exit("sweep_decision_table: --seeds and --jobs must be at least 1")

    moving = [v for v in args.speeds if v > 0]
    jobs = [(mu, v, h) for mu in args.mu for v in moving for h in args.offsets]
    results = []
    if args.from_csv:
        try:
            with open(args.from_csv, newline="") as f:
                rows = list(csv.DictReader(f))
            results = [{"mu": float(r["mu"]), "speed": float(r["speed"]), "offset": float(r["offset"]),
                        "falls": int(r["falls"]), "speed_mps": float(r["speed_mps"]), "slip_cm": float(r["slip_cm"]),
                        "base_height_m": float(r["base_height_m"]) if r.get("base_height_m") else None,
                        "slip_cm_per_seed": [float(x) for x in r["slip_cm_per_seed"].split(";")]}
                       for r in rows]
        except (OSError, KeyError, ValueError) as e:
            sys.exit(f"sweep_decision_table: {args.from_csv}: cannot read the sweep ({e})")
        # Only the runs of the requested grid (a table may use a subset of a sweep's offsets).
        wanted = {(mu, v, h) for mu, v, h in jobs}
        results = [r for r in results if (r["mu"], r["speed"], r["offset"]) in wanted]
        have = {(r["mu"], r["speed"], r["offset"]) for r in results}
        missing = [j for j in jobs if j not in have]
        if missing:
            sys.exit(f"sweep_decision_table: {args.from_csv} lacks {len(missing)} runs, e.g. mu {missing[0][0]} "
                     f"speed {missing[0][1]} offset {missing[0][2]}")
        jobs = []
    if jobs:
        with tempfile.TemporaryDirectory(prefix="quadfx-decision-") as tmp:
            rows = args.rows or os.path.join(tmp, "rows.jsonl")
            try:
                results = pool_cells(sweep(args.sim, sweep_grid(args, moving), rows, args.jobs), jobs)
            except RuntimeError as e:
                sys.exit(f"sweep_decision_table: {e}")

    rule = Rule(max_offset=args.max_offset, min_speed_ratio=args.min_speed_ratio, min_gain=args.min_gain,
                min_gain_cm=args.min_gain_cm, z=args.z)
    table, choices, moves = derive(results, args.mu, args.speeds, args.offsets, rule)
    for mu, v, best, nominal, why in choices:
        drop = ""
        if best["base_height_m"] is not None and nominal["base_height_m"] is not None:
            drop = f"  body {100 * (best['base_height_m'] - nominal['base_height_m']):+.1f} cm"
        print(f"mu {mu:4.2f} v {v:3.1f}: offset {best['offset']:+.2f} m{drop}  slip {best['slip_cm']:.2f} cm "
              f"(nominal {nominal['slip_cm']:.2f}, falls {nominal['falls']})  speed {best['speed_mps']:.2f}  [{why}]")
    for mu, v, before, after in moves:
        print(f"path: mu {mu:4.2f} v {v:3.1f}: {before:+.2f} m on its own -> {after:+.2f} m", file=sys.stderr)

    spec = {
        "name": "decision_table",
        "comment": ("CoM height offset from the friction estimate and the planar speed, derived by "
                    "host_sim/train/sweep_decision_table.py: trot, multiply floors, "
                    f"{args.seeds} seeds x {args.seconds:g} s per cell and offset; {rule.describe()}; motor strength "
                    f"{args.motor_strength} per seed. Rows: friction_axis; "
                    "columns: speed_axis_mps."),
        "friction_axis": args.mu,
        "speed_axis_mps": args.speeds,
        "com_height_offset_m": table,
    }
    write_atomic(args.out, lambda f: f.write(format_table_json(spec)))
    print(f"wrote {args.out}", file=sys.stderr)
    if args.csv and not args.from_csv:
        results.sort(key=lambda r: (r["mu"], r["speed"], r["offset"]))

        def write_csv(f):
            w = csv.DictWriter(f, fieldnames=["mu", "speed", "offset", "falls", "speed_mps", "slip_cm",
                                              "base_height_m", "slip_cm_per_seed"])
            w.writeheader()
            w.writerows([{**r, "slip_cm_per_seed": ";".join(f"{x:.6f}" for x in r["slip_cm_per_seed"])}
                         for r in results])
        write_atomic(args.csv, write_csv, newline="")
        print(f"wrote {args.csv}", file=sys.stderr)


if __name__ == "__main__":
    main()
