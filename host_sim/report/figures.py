"""The report's figures (PNG, byte-reproducible): Figure 4 copied from the training run,
Figures 5 and 6 from runs the report makes itself, Figures 7 and 8 from the rows."""
import csv
import math
import os
import subprocess
import sys

import matplotlib

from rows import GAITS, POLICY_SEEDS, fig7_axes, mean, policy_state, std

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PNG_META = {"Software": None}  # byte-reproducible PNGs (no version string)


def savefig(fig, path):
    fig.savefig(path, dpi=90, metadata=PNG_META)
    plt.close(fig)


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
