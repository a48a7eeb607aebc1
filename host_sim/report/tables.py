"""The report's tables (Markdown): Tables 5 - 7 beside the paper's figures, the README's
headline, the derived decision table beside the shipped one."""
import math

from decision_rule import Rule, derive, pool_cells
from rows import (FIXED_LOW, GAITS, MODES, POLICY_SEEDS, SHIPPED_POLICY, T7_MUS, T7_SPEEDS, agg, fig7_axes,
                  policy_state, t7_label, t7_runs)

# The paper's figures (Zhang et al. 2025, Tables 5 - 7).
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


def f(v, d=3):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{d}f}"


def pm(v, sd, d=3):
    return f"{f(v, d)} ± {f(sd, d)}"


def table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out) + "\n"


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


def derive_table(R, mode, rule=None):
    """The decision table of one combine mode from the Figure 7 grid (the policy trotting at
    fixed offsets), by decision_rule's rule with its default thresholds (the shipped table's).
    Returns (spec, notes, slip at the nominal offset, slip at the chosen offset, offsets), or
    None when the grid is missing or incomplete."""
    rule = rule or Rule()
    mus, vs, hs = fig7_axes(R, mode)
    if len(mus) < 2 or len(hs) < 2:
        return None
    jobs = [(mu, v, h) for mu in mus for v in vs for h in hs]
    try:
        results = pool_cells([s for mu, v, h in jobs for s in R.select("policy", "trot", v, mu, mode, com=h)], jobs)
    except RuntimeError:
        return None
    # The decision table's speed axis starts at standstill (nominal height).
    speeds = [0.0] + vs if vs[0] > 0 else vs
    grid, choices, moves = derive(results, mus, speeds, hs, rule)
    notes = [f"mu {mu:g}, {v:g} m/s: {best['offset']:+.2f} m ({why})" for mu, v, best, _, why in choices
             if why.startswith("every offset")]
    notes += [f"mu {mu:g}, {v:g} m/s: {before:+.2f} m on its own, {after:+.2f} m on the column's path through friction"
              for mu, v, before, after in moves]
    by_cell = {(r["mu"], r["speed"], r["offset"]): r for r in results}
    slip_nom = {(mu, v): nominal["slip_cm"] for mu, v, _, nominal, _ in choices}
    slip_best = {(mu, v): by_cell[(mu, v, min(hs, key=lambda h: abs(h - grid[i][speeds.index(v)])))]["slip_cm"]
                 for i, mu in enumerate(mus) for v in vs}
    spec = {"name": "decision_table",
            "comment": (f"CoM height offset from the friction estimate and the planar speed, derived by quadfx-sim report "
                        f"from the Figure 7 grid ({mode} floors, policy trotting at fixed offsets {', '.join(f'{h:+g}' for h in hs)} m, "
                        f"host_sim/train/decision_rule.py): {rule.describe()}. "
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
