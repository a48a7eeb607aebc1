"""The decision layer's rule: which CoM height offset each (friction, speed) cell of the
decision table gets, from runs of the trained policy trotting at fixed offsets.

The one definition of that rule; `sweep_decision_table.py` (which made the shipped
weights/decision_table.json) and the report (`quadfx-sim report`, its tables derived from the
Figure 7 grid) both call `derive`.

Per moving cell, among the offsets up to `max_offset`: the one with the lowest pooled foot slip
among those that never fell and kept `min_speed_ratio` of the commanded speed. An offset other
than the nominal one (the offset nearest 0) must beat the nominal slip by `min_gain` (relative)
and `min_gain_cm` (absolute), and significantly: the seeds are paired (seed k draws the same
motor strengths at every offset) and the mean per-seed reduction must exceed `z` standard
errors. A cell where every offset fell or was slow takes the fewest falls, then the fastest.
The zero-speed column is the nominal height. The table is then made non-decreasing along the
friction axis at every speed (at least as low on a more slippery floor) by an isotonic fit of
each column, rounded to the offsets tried.

A cell's runs (`pool_cells`): {"mu", "speed", "offset", "falls", "speed_mps", "slip_cm",
"base_height_m", "slip_cm_per_seed"}: slip pooled over every stance of every seed, speed the
mean over seeds, falls the total, the per-seed slips in seed order.
Standard library only.
"""
import json
import math


class Rule:
    """The rule's thresholds (defaults: the ones that made the shipped table)."""

    def __init__(self, max_offset=0.0, min_speed_ratio=0.9, min_gain=0.05, min_gain_cm=0.1, z=2.0):
        self.max_offset = max_offset
        self.min_speed_ratio = min_speed_ratio
        self.min_gain = min_gain
        self.min_gain_cm = min_gain_cm
        self.z = z

    def describe(self):
        """The rule in one clause (for a table's comment)."""
        return (f"the offset with the lowest foot slip among those up to {self.max_offset:+g} m without falls that "
                f"kept {self.min_speed_ratio:g} of the command (nominal unless {self.min_gain:g} and "
                f"{self.min_gain_cm:g} cm better, and by {self.z:g} standard errors of the paired per-seed "
                "reduction), then made monotone in friction (at least as low on slipperier floors) by an isotonic "
                "fit per speed")


def pool_cells(summaries, jobs):
    """One result per (mu, speed, offset) of `jobs` from per-seed run summaries (quadfx-sim
    sweep rows), pooled as `quadfx-sim run --seeds` pools them. Raises RuntimeError when a job
    has no runs."""
    cells = {}
    for s in summaries:
        key = (round(s["ground_mu"], 6), round(s["commands"]["vx_mps"], 6), round(s["commands"]["com_height_offset_m"], 6))
        cells.setdefault(key, []).append(s)
    out = []
    for mu, v, h in jobs:
        runs = sorted(cells.get((round(mu, 6), round(v, 6), round(h, 6)), []), key=lambda s: s["seed"])
        if not runs:
            raise RuntimeError(f"the sweep has no rows for mu {mu} speed {v} offset {h}")
        stances = sum(int(s["stances"]) for s in runs)
        slip = sum(s["slip_cm_mean"] * s["stances"] for s in runs) / stances if stances else 0.0
        # Rounded as the sweep's CSV stores them, so a table chosen from the CSV is the one chosen here.
        out.append({"mu": mu, "speed": v, "offset": h, "falls": sum(int(s["falls"]) for s in runs),
                    "speed_mps": sum(s["speed_mps"] for s in runs) / len(runs), "slip_cm": slip,
                    "base_height_m": round(sum(s["base_height_mean_m"] for s in runs) / len(runs), 6),
                    "slip_cm_per_seed": [round(float(s["slip_cm_mean"]), 6) for s in runs]})
    return out


def paired_reduction(nominal, other):
    """Mean and standard error of the per-seed slip reduction nominal - other (None: unpaired)."""
    a, b = nominal["slip_cm_per_seed"], other["slip_cm_per_seed"]
    if len(a) != len(b) or len(a) < 2:
        return None
    d = [x - y for x, y in zip(a, b)]
    mean = sum(d) / len(d)
    var = sum((x - mean) ** 2 for x in d) / (len(d) - 1)
    return mean, math.sqrt(var / len(d))


def choose(rows, speed, rule):
    """The offset of one cell (rows: one per offset): (chosen row, why)."""
    rows = [r for r in rows if r["offset"] <= rule.max_offset + 1e-9]
    nominal = min(rows, key=lambda r: abs(r["offset"]))
    ok = [r for r in rows if r["falls"] == 0 and r["speed_mps"] >= rule.min_speed_ratio * speed]
    if ok:
        best = min(ok, key=lambda r: r["slip_cm"])
        gain = nominal["slip_cm"] - best["slip_cm"]
        if nominal in ok:
            if gain < rule.min_gain * nominal["slip_cm"] or gain < rule.min_gain_cm:
                return nominal, "nominal (no offset beats it by the minimum gain)"
            paired = paired_reduction(nominal, best)
            if paired is not None and paired[0] <= rule.z * paired[1]:
                return nominal, (f"nominal (the best offset's per-seed reduction {paired[0]:.2f} +- {paired[1]:.2f} cm "
                                 f"is within {rule.z:g} standard errors)")
        return best, "lowest slip, no falls, speed kept"
    best = min(rows, key=lambda r: (r["falls"], -r["speed_mps"]))
    return best, "every offset fell or was slow: fewest falls, then fastest"


def isotonic(values):
    """Least-squares non-decreasing fit of a sequence (pool adjacent violators)."""
    blocks = []  # [mean, count]
    for v in values:
        blocks.append([v, 1])
        while len(blocks) > 1 and blocks[-2][0] > blocks[-1][0]:
            m2, n2 = blocks.pop()
            m1, n1 = blocks.pop()
            blocks.append([(m1 * n1 + m2 * n2) / (n1 + n2), n1 + n2])
    return [m for m, n in blocks for _ in range(n)]


def shape_violations(table, tol=1e-9):
    """Cells that break the decision layer's shape: (row, col, what)."""
    bad = []
    for i, row in enumerate(table):
        if row and abs(row[0]) > tol:
            bad.append((i, 0, f"offset {row[0]:+g} m at the zero-speed column (must be 0)"))
    for i in range(1, len(table)):
        for j, x in enumerate(table[i]):
            if x < table[i - 1][j] - tol:
                bad.append((i, j, f"offset {x:+g} m below the more slippery cell's {table[i - 1][j]:+g} m"))
    return bad


def give_shape(table, offsets):
    """Each moving column made monotone in friction (lower on slipperier floors) by an isotonic
    fit, each value then rounded to the nearest offset tried (rounding to a sorted grid keeps
    the order). Column 0 (standing) stays nominal."""
    fit = [list(map(float, row)) for row in table]
    grid = sorted(offsets)
    for j in range(1, len(fit[0])):
        col = isotonic([row[j] for row in fit])
        for i, x in enumerate(col):
            fit[i][j] = x
    return [[row[0]] + [min(grid, key=lambda g: (abs(g - x), g)) for x in row[1:]] for row in fit]


def derive(results, mus, speeds, offsets, rule):
    """The decision table (rows: mus, columns: speeds, 0 for a speed <= 0) from the pooled
    cells `results` (every (mu, moving speed, offset) present). Returns (table, choices,
    moves): choices one (mu, v, chosen, nominal, why) per moving cell before the shape fit,
    moves one (mu, v, before, after) per cell the fit changed."""
    table, choices = [], []
    for mu in mus:
        row = []
        for v in speeds:
            if v <= 0:
                row.append(0.0)
                continue
            cell = [r for r in results if r["mu"] == mu and r["speed"] == v]
            best, why = choose(cell, v, rule)
            nominal = min(cell, key=lambda r: abs(r["offset"]))
            choices.append((mu, v, best, nominal, why))
            row.append(round(best["offset"], 4))
        table.append(row)
    shaped = give_shape(table, [h for h in offsets if h <= rule.max_offset + 1e-9])
    moves = [(mu, v, table[i][j], shaped[i][j]) for i, mu in enumerate(mus) for j, v in enumerate(speeds)
             if shaped[i][j] != table[i][j]]
    return [[round(x, 4) for x in row] for row in shaped], choices, moves


def format_table_json(spec):
    """A decision-table spec (quadfx-codegen's input) as JSON with one line per axis and per
    table row (diffs stay readable)."""
    def nums(v):
        return "[" + ", ".join(f"{x:g}" for x in v) + "]"
    rows = ",\n    ".join(nums(r) for r in spec["com_height_offset_m"])
    return ("{\n"
            f'  "name": {json.dumps(spec["name"])},\n'
            f'  "comment": {json.dumps(spec["comment"])},\n'
            f'  "friction_axis": {nums(spec["friction_axis"])},\n'
            f'  "speed_axis_mps": {nums(spec["speed_axis_mps"])},\n'
            f'  "com_height_offset_m": [\n    {rows}\n  ]\n'
            "}\n")
