"""The decision layer's rule: which CoM height offset each (friction, speed) cell of the
decision table gets, from runs of the trained policy trotting at fixed offsets.

The one definition of that rule; `sweep_decision_table.py` (which made the shipped
weights/decision_table.json) and the report (`quadfx-sim report`, its tables derived from the
Figure 7 grid) both call `derive`.

A speed column's offsets are chosen together (`column_path`), because the decision layer
interpolates the table bilinearly: an estimate between two friction rows whose offsets differ
gets an offset between them, and the policy's slip against the offset is not convex (at 0.5 m/s
on mu 0.1 - 0.2 both -0.10 m and nominal slip less than -0.05 m). The column is the non-decreasing
sequence (at least as low on a more slippery floor) that minimises the cells' own slip plus the
slip along every segment between neighbouring rows as the interpolation walks it, the slip at a
point between two rows taken as the blend of their measured slip-against-offset curves. Among
the offsets up to `max_offset`, only those that never fell and kept `min_speed_ratio` of the
commanded speed count, unless no monotone path avoids the others. An offset other than the
nominal one (the offset nearest 0) pays a charge: `min_gain` of the nominal slip (relative),
`min_gain_cm` (absolute), and `z` standard errors of its paired per-seed reduction (seed k draws
the same motor strengths at every offset), so a cell leaves the nominal height only for a gain
larger than the seeds' noise. The zero-speed column is the nominal height. `choose` is the rule
for one cell on its own; the cells where the path differs from it are reported.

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
        return (f"per speed, the offsets up to {self.max_offset:+g} m, without falls and keeping "
                f"{self.min_speed_ratio:g} of the command, that are monotone in friction (at least as low on "
                "slipperier floors) and minimise the foot slip at the rows and along the interpolation between "
                f"them (an offset off nominal charged {self.min_gain:g} of the nominal slip, {self.min_gain_cm:g} cm "
                f"and {self.z:g} standard errors of its paired per-seed reduction)")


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


# Slip charged for a sweep offset that fell or was slow when the interpolation passes through it, cm.
INFEASIBLE_CM = 100.0
# Samples along one friction segment of the path (the trapezoid rule over t in [0, 1]).
SEGMENT_SAMPLES = 21


def feasible(row, speed, rule):
    return row["falls"] == 0 and row["speed_mps"] >= rule.min_speed_ratio * speed


def slip_curve(cell, speed, rule):
    """The row's slip against the offset, linear between the offsets tried, with an offset that
    fell or was slow charged INFEASIBLE_CM: x -> cm."""
    pts = sorted((r["offset"], r["slip_cm"] + (0.0 if feasible(r, speed, rule) else INFEASIBLE_CM)) for r in cell)

    def at(x):
        if x <= pts[0][0]:
            return pts[0][1]
        for (x0, y0), (x1, y1) in zip(pts, pts[1:]):
            if x <= x1:
                return y0 + (y1 - y0) * (x - x0) / (x1 - x0)
        return pts[-1][1]
    return at


def segment_cost(lo, hi, a, b):
    """Mean slip along the decision layer's interpolation between two friction rows: the estimate
    at fraction t of the way from row lo's friction to row hi's gets offset a + t (b - a), and its
    slip is taken as (1 - t) lo(offset) + t hi(offset)."""
    n = SEGMENT_SAMPLES - 1
    total = 0.0
    for k in range(SEGMENT_SAMPLES):
        t = k / n
        x = a + t * (b - a)
        w = 0.5 if k in (0, n) else 1.0
        total += w * ((1 - t) * lo(x) + t * hi(x))
    return total / n


def off_nominal_charge(nominal, row, rule):
    """What an offset other than the nominal one pays for being chosen, cm: the minimum gain
    (relative and absolute) and `z` standard errors of its paired per-seed reduction, so a
    cell leaves the nominal height only for a gain that is larger than the seeds' noise."""
    charge = max(rule.min_gain * nominal["slip_cm"], rule.min_gain_cm)
    paired = paired_reduction(nominal, row)
    if paired is not None:
        charge = max(charge, rule.z * paired[1])
    return charge


def column_path(cells, speed, rule):
    """One speed column's offsets (cells: per friction row, its runs one per offset), chosen
    together: the non-decreasing sequence (at least as low on a slipperier floor) that minimises
    each cell's own slip plus the slip along the friction axis between rows as the decision
    layer interpolates it (segment_cost per pair of neighbouring rows) plus each off-nominal
    cell's charge. An offset that fell or kept less than `min_speed_ratio` of the speed is taken
    only when no monotone path avoids it (fewest falls first, then fastest). Returns [(chosen
    row, nominal row, why)] per friction row."""
    curves = [slip_curve(c, speed, rule) for c in cells]
    nominals = [min(c, key=lambda r: abs(r["offset"])) for c in cells]
    cands, charges = [], []
    for c, curve, nominal in zip(cells, curves, nominals):
        ok = sorted(c, key=lambda r: r["offset"])
        # An offset that fell or was slow stays a candidate (a monotone path always exists) but
        # only as a last resort: ranked by fewest falls, then fastest.
        bad = sorted((r for r in ok if not feasible(r, speed, rule)), key=lambda r: (r["falls"], -r["speed_mps"]))
        rank = {id(r): i for i, r in enumerate(bad)}
        nominal_ok = feasible(nominal, speed, rule)
        charge = []
        for r in ok:
            if id(r) in rank:
                charge.append(INFEASIBLE_CM * (1 + rank[id(r)]))
            elif r is nominal or not nominal_ok:
                charge.append(0.0)
            else:
                charge.append(off_nominal_charge(nominal, r, rule))
        cands.append(ok)
        # A cell's own slip counts once (the floors at the table's rows), the path between rows
        # once per segment, an off-nominal cell's charge once.
        charges.append([ch + curve(r["offset"]) for ch, r in zip(charge, ok)])
    # best[i][k]: cost of rows 0..i with row i at cands[i][k]; ties go to the offset nearer nominal.
    best = [[(charges[0][k], None) for k in range(len(cands[0]))]]
    for i in range(1, len(cells)):
        layer = []
        for k, r in enumerate(cands[i]):
            options = [(best[i - 1][m][0] + segment_cost(curves[i - 1], curves[i], p["offset"], r["offset"]), m)
                       for m, p in enumerate(cands[i - 1]) if p["offset"] <= r["offset"] + 1e-9]
            cost, m = min(options, key=lambda o: (round(o[0], 9), abs(cands[i - 1][o[1]]["offset"])))
            layer.append((cost + charges[i][k], m))
        best.append(layer)
    k = min(range(len(cands[-1])), key=lambda k: (round(best[-1][k][0], 9), abs(cands[-1][k]["offset"])))
    path = []
    for i in range(len(cells) - 1, -1, -1):
        path.append(cands[i][k])
        k = best[i][k][1]
    path.reverse()
    out = []
    for r, nominal in zip(path, nominals):
        if not feasible(r, speed, rule):
            why = "every offset fell or was slow: fewest falls, then fastest"
        elif r is nominal:
            why = "nominal"
        else:
            why = f"lowest slip along the friction axis ({r['slip_cm']:.2f} cm here, nominal {nominal['slip_cm']:.2f})"
        out.append((r, nominal, why))
    return out


def derive(results, mus, speeds, offsets, rule):
    """The decision table (rows: mus, columns: speeds, 0 for a speed <= 0) from the pooled
    cells `results` (every (mu, moving speed, offset) present), a column at a time by
    column_path. Returns (table, choices, moves): choices one (mu, v, chosen, nominal, why) per
    moving cell, moves one (mu, v, alone, chosen) per cell whose offset differs from the one
    `choose` gives the cell on its own (what the path through friction changed)."""
    allowed = [h for h in offsets if h <= rule.max_offset + 1e-9]
    table = [[0.0] * len(speeds) for _ in mus]
    choices, moves = [], []
    for j, v in enumerate(speeds):
        if v <= 0:
            continue
        cells = [[r for r in results if r["mu"] == mu and r["speed"] == v and any(abs(r["offset"] - h) < 1e-9 for h in allowed)]
                 for mu in mus]
        for i, (mu, cell, (r, nominal, why)) in enumerate(zip(mus, cells, column_path(cells, v, rule))):
            table[i][j] = round(r["offset"], 4)
            choices.append((mu, v, r, nominal, why))
            alone = round(choose(cell, v, rule)[0]["offset"], 4)
            if alone != table[i][j]:
                moves.append((mu, v, alone, table[i][j]))
    return table, choices, moves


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
