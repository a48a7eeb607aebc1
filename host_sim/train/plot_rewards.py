#!/usr/bin/python3
"""Reward curves of a quadfx-train policy run, laid out like the paper's Figure 4.

usage: /usr/bin/python3 plot_rewards.py progress.csv reward_curves.png
Panels: total reward, kinematic tracking, gait execution, motion stability, motion constraints
(mean reward per policy step, weighted, per iteration), plus speed tracking and falls.
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: plot_rewards.py progress.csv out.png")
    src, dst = sys.argv[1], sys.argv[2]
    with open(src, newline="") as f:
        rows = [{k.strip(): v for k, v in r.items() if k} for r in csv.DictReader(f)]
    if not rows:
        sys.exit(f"{src}: no rows")

    def series(name):
        xs, ys = [], []
        for r in rows:
            x, y = r.get("samples"), (r.get(name) or "").strip()
            if x and y:
                xs.append(float(x) / 1e6)
                ys.append(float(y))
        return xs, ys

    panels = [
        ("rew_total", "total"),
        ("grp_kinematic_tracking", "kinematic tracking"),
        ("grp_gait_execution", "gait execution"),
        ("grp_motion_stability", "motion stability"),
        ("grp_motion_constraints", "motion constraints"),
        ("tracking_kernel", "velocity tracking exp(-e^2/0.25)"),
        ("fall_rate", "falls per episode"),
        ("level", "curriculum level"),
    ]
    fig, axes = plt.subplots(2, 4, figsize=(16, 7))
    for ax, (key, title) in zip(axes.flat, panels):
        xs, ys = series(key)
        if xs:
            ax.plot(xs, ys, lw=1.0)
        ax.set_title(title)
        ax.set_xlabel("samples (M)")
        ax.grid(alpha=0.3)
    fig.suptitle(f"quadfx-train policy: reward per policy step ({os.path.basename(os.path.dirname(os.path.abspath(src)))})")
    fig.tight_layout()
    tmp = dst + ".tmp.png"
    fig.savefig(tmp, dpi=90)
    os.replace(tmp, dst)


if __name__ == "__main__":
    main()
