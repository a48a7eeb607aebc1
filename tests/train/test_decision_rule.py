"""The decision rule (host_sim/train/decision_rule.py) on synthetic runs, and the report's
derivation (host_sim/report/tables.py) giving the rule's table from the same runs.

usage: test_decision_rule.py REPO_ROOT
"""
import os
import random
import sys
import unittest

REPO = sys.argv.pop(1) if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "..")
sys.path.insert(0, os.path.join(REPO, "host_sim", "train"))
sys.path.insert(0, os.path.join(REPO, "host_sim", "report"))

from decision_rule import Rule, derive, pool_cells, segment_cost, shape_violations  # noqa: E402
from rows import Rows  # noqa: E402
from tables import derive_table  # noqa: E402

OFFSETS = [-0.10, -0.05, 0.0]
MUS = [0.05, 0.2, 1.0]
SPEEDS = [0.5, 1.5]


def summary(mu, v, h, seed, slip_cm, falls=0, speed_ratio=1.0):
    return {"controller": "policy", "gait": "trot", "combine": "multiply", "seconds": 10, "seed": seed,
            "ground_mu": mu, "commands": {"vx_mps": v, "com_height_offset_m": h}, "stances": 100,
            "slip_cm_mean": slip_cm, "falls": falls, "speed_mps": speed_ratio * v, "base_height_mean_m": 0.3 + h,
            "contact_agreement": 0.9, "com_height_change_m": h}


def slip(mu, v, h, seed):
    """Synthetic slip: at 0.5 m/s on mu <= 0.2 the lowest offset slips 1 cm less on every seed
    (a clear gain); elsewhere -0.05 m slips 0.2 cm less on average but +1.5 / -1.1 cm seed by
    seed (within two standard errors: noise), -0.10 m 0.3 cm more."""
    base = 2.0 + 0.1 * seed
    if h == -0.10:
        return base - 1.0 if v == 0.5 and mu <= 0.2 else base + 0.3
    if h == -0.05:
        return base - (1.5 if seed % 2 else -1.1)
    return base


def runs():
    return [summary(mu, v, h, seed, slip(mu, v, h, seed)) for mu in MUS for v in SPEEDS for h in OFFSETS
            for seed in range(1, 5)]


class DecisionRule(unittest.TestCase):
    def table(self, rows):
        jobs = [(mu, v, h) for mu in MUS for v in SPEEDS for h in OFFSETS]
        table, _, _ = derive(pool_cells(rows, jobs), MUS, [0.0] + SPEEDS, OFFSETS, Rule())
        return table

    def test_clear_gain_lowers_noise_does_not(self):
        self.assertEqual(self.table(runs()), [[0.0, -0.1, 0.0], [0.0, -0.1, 0.0], [0.0, 0.0, 0.0]])

    def test_an_offset_that_falls_is_not_chosen(self):
        rows = [dict(r, falls=1) if r["commands"]["com_height_offset_m"] == -0.10 else r for r in runs()]
        self.assertEqual(self.table(rows), [[0.0] * 3] * 3)

    def test_a_significant_gain_is_needed(self):
        # The same -0.2 cm on every seed is significant: -0.05 m wherever -0.10 m is not better.
        rows = [dict(r, slip_cm_mean=2.0 + 0.1 * r["seed"] - 0.2) if r["commands"]["com_height_offset_m"] == -0.05 else r
                for r in runs()]
        self.assertEqual(self.table(rows), [[0.0, -0.1, -0.05], [0.0, -0.1, -0.05], [0.0, -0.05, -0.05]])

    def test_a_cell_between_two_offsets_is_held_where_the_interpolation_crosses_a_hump(self):
        # One column, mu 0.1 - 0.3: -0.10 m slips 1 cm less than nominal on mu 0.1 / 0.15 and
        # only 0.1 cm less on mu 0.2 (below the minimum gain: nominal on its own), -0.05 m is a
        # hump (5 cm) up to mu 0.2. Going -0.10 -> 0 between mu 0.15 and 0.2 would put every
        # estimate between them through the hump; between 0.2 and 0.3 it is only 2.2 cm.
        mus, offsets = [0.1, 0.15, 0.2, 0.3], [-0.10, -0.05, 0.0]
        cm = {0.1: (2.0, 5.0, 3.0), 0.15: (2.0, 5.0, 3.0), 0.2: (2.4, 5.0, 2.5), 0.3: (3.0, 2.2, 2.0)}
        rows = [summary(mu, 0.5, h, seed, cm[mu][k]) for mu in mus for k, h in enumerate(offsets) for seed in range(1, 5)]
        jobs = [(mu, 0.5, h) for mu in mus for h in offsets]
        table, choices, moves = derive(pool_cells(rows, jobs), mus, [0.0, 0.5], offsets, Rule())
        self.assertEqual([r[1] for r in table], [-0.1, -0.1, -0.1, 0.0])
        self.assertEqual(moves, [(0.2, 0.5, 0.0, -0.1)])  # on its own the cell stays nominal

    def test_the_path_is_monotone_whatever_the_runs(self):
        rng = random.Random(7)
        mus, speeds, offsets = [0.05, 0.1, 0.2, 0.4, 1.0], [0.5, 1.5], [-0.10, -0.07, -0.04, -0.01, 0.0]
        for _ in range(30):
            rows = [dict(summary(mu, v, h, seed, rng.uniform(1.0, 6.0)), falls=int(rng.random() < 0.15))
                    for mu in mus for v in speeds for h in offsets for seed in range(1, 4)]
            jobs = [(mu, v, h) for mu in mus for v in speeds for h in offsets]
            results = pool_cells(rows, jobs)
            table, choices, _ = derive(results, mus, [0.0] + speeds, offsets, Rule())
            self.assertEqual(shape_violations(table), [])
            self.assertEqual(len(choices), len(mus) * len(speeds))

    def test_segment_cost_is_the_mean_slip_along_the_interpolation(self):
        flat = lambda x: 3.0  # noqa: E731
        self.assertAlmostEqual(segment_cost(flat, flat, -0.1, 0.0), 3.0)
        # Slip linear in the offset on both rows: the mean over the straight path is the midpoint's.
        lin = lambda x: 2.0 - 10.0 * x  # noqa: E731
        self.assertAlmostEqual(segment_cost(lin, lin, -0.1, 0.0), 2.5)

    def test_report_derives_the_rules_table(self):
        derived = derive_table(Rows([{"summary": s} for s in runs()], REPO), "multiply")
        self.assertIsNotNone(derived)
        self.assertEqual(derived[0]["com_height_offset_m"], self.table(runs()))


if __name__ == "__main__":
    unittest.main()
