#!/usr/bin/env python3
"""Measured foot contact against the desired contact schedule, per bin of each foot's phase.

usage: contact_by_phase.py [--bins N] [--skip S] TIMESERIES_CSV [...]

Reads the timeseries.csv that `quadfx-sim run --out DIR` writes and prints, for every foot, the
share of samples in contact (normal force above 1 N) in each phase bin, the desired contact
(schedule above 0.5, as the contact-agreement metric counts it) and the share of samples of all
feet that disagree: a late touchdown shows as disagreement in the first bins of the stance,
an early lift-off in its last bins. Uses only the Python standard library.
"""
import argparse
import csv
import sys

LEGS = ("FL", "FR", "RL", "RR")
FORCE_N = 1.0        # host_sim MetricsConfig::contact_force_threshold_n
DESIRED = 0.5        # host_sim MetricsConfig::desired_contact_threshold


def table(path, bins, skip_s):
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        sys.exit(f"contact_by_phase: {path}: {e.strerror}")
    need = ["t_s"] + [f"{c}_{l}" for c in ("phase", "desired_contact", "normal_force_n") for l in LEGS]
    if not rows or any(k not in rows[0] for k in need):
        sys.exit(f"contact_by_phase: {path}: not a quadfx-sim timeseries.csv (needs columns {', '.join(need)})")
    zeros = lambda: [[0] * bins for _ in LEGS]  # noqa: E731
    meas, des, agree, count = zeros(), zeros(), zeros(), zeros()
    try:
        for r in rows:
            if float(r["t_s"]) <= skip_s:
                continue
            for i, leg in enumerate(LEGS):
                b = min(bins - 1, max(0, int(float(r[f"phase_{leg}"]) * bins)))
                m = float(r[f"normal_force_n_{leg}"]) > FORCE_N
                d = float(r[f"desired_contact_{leg}"]) > DESIRED
                meas[i][b] += m
                des[i][b] += d
                agree[i][b] += m == d
                count[i][b] += 1
    except ValueError as e:
        sys.exit(f"contact_by_phase: {path}: {e}")
    total = sum(map(sum, count))
    if total == 0:
        sys.exit(f"contact_by_phase: {path}: no samples after {skip_s:g} s")
    share = lambda a, i, b: a[i][b] / count[i][b] if count[i][b] else 0.0  # noqa: E731
    print(f"{path}: contact agreement {sum(map(sum, agree)) / total:.3f} ({total} foot samples after {skip_s:g} s)")
    print("phase      " + " ".join(f"{b / bins:4.2f}" for b in range(bins)))
    for i, leg in enumerate(LEGS):
        print(f"{leg} contact " + " ".join(f"{share(meas, i, b):4.2f}" for b in range(bins)))
        print(f"{leg} desired " + " ".join(f"{share(des, i, b):4.2f}" for b in range(bins)))
    mism = []
    for b in range(bins):
        n = sum(count[i][b] for i in range(len(LEGS)))
        mism.append(1.0 - sum(agree[i][b] for i in range(len(LEGS))) / n if n else 0.0)
    print("disagree   " + " ".join(f"{v:4.2f}" for v in mism))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("csv", nargs="+", help="timeseries.csv from quadfx-sim run --out DIR")
    ap.add_argument("--bins", type=int, default=20, help="phase bins (default 20)")
    ap.add_argument("--skip", type=float, default=2.0, help="seconds skipped at the start (default 2, as the metrics)")
    a = ap.parse_args()
    if a.bins < 1 or a.bins > 200:
        sys.exit("contact_by_phase: --bins must be 1 .. 200")
    for p in a.csv:
        table(p, a.bins, a.skip)


if __name__ == "__main__":
    main()
