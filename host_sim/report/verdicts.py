"""The report's verdict on each of the paper's claims, from the rows."""
import statistics

from rows import FIXED_LOW, GAITS, LOW_MUS, MODES, T5_SPEEDS, T7_SPEEDS, t7_runs


def mean_range(xs):
    return f"{statistics.fmean(xs):.3f} ({min(xs):.3f} - {max(xs):.3f})"


def verdict_contact(v5):
    parts = []
    for mode in ["average"]:  # mu 1.0: the modes are the same floor
        ref = v5.get(("reference", mode), {})
        wins, clear, total, lines, falls = 0, 0, 0, [], 0
        for gait in GAITS:
            for v in T5_SPEEDS:
                a, b = ref.get((gait, v, "tanh")), ref.get((gait, v, "binary"))
                if a and b:
                    total += 1
                    wins += a.agree > b.agree
                    # Clear: the difference exceeds the larger of the two spreads over seeds.
                    clear += a.agree - b.agree > max(a.agree_sd, b.agree_sd)
                    falls += a.falls + b.falls
                    lines.append(f"{gait} {v:g}: {a.agree:.3f} ± {a.agree_sd:.3f} vs {b.agree:.3f} ± {b.agree_sd:.3f}")
        if total:
            word = "holds" if clear == total else "holds partly" if clear else "does not hold"
            parts.append(f"reference gait (tanh vs binary, mean ± std over seeds): tanh agrees better in {wins} of "
                         f"{total} gait x speed cells, by more than the spread over seeds in {clear} ({word}; "
                         + "; ".join(lines) + f"; {falls} of the runs fell, their agreement is over the time before the fall)")
        pol = v5.get(("policy", mode), {})
        if not any(k[2] == "binary" for k in pol):
            parts.append("learned policies: no binary-schedule policy is trained yet, so the claim cannot be "
                         "judged for policies")
        else:
            # Per cell: each schedule's training seeds (each the mean over its simulation seeds).
            better, clear, reverse, total, lines = 0, 0, 0, 0, []
            for gait in GAITS:
                for v in T5_SPEEDS:
                    t, b = pol.get((gait, v, "tanh"), []), pol.get((gait, v, "binary"), [])
                    if t and b:
                        total += 1
                        better += statistics.fmean(t) > statistics.fmean(b)
                        clear += min(t) > max(b)
                        reverse += min(b) > max(t)
                        lines.append(f"{gait} {v:g}: {mean_range(t)} vs {mean_range(b)}")
            if total:
                word = "holds" if clear == total else "holds partly" if clear else "does not hold"
                parts.append(f"learned policies (tanh vs binary, one recipe and budget, mean and range over "
                             f"{min(len(x) for x in pol.values())} training seeds): tanh agrees better on average in "
                             f"{better} of {total} cells, every tanh seed above every binary seed in {clear}, every "
                             f"binary seed above every tanh seed in {reverse} ({word}; " + "; ".join(lines) + ")")
    return "Claim 1 (tanh tracks the desired contact sequence better than binary, every gait): " + (
        "; ".join(parts) if parts else "no Table 5 rows") + "."


def verdict_com(R):
    parts = []
    for mode in MODES:
        lower, clear, total, detail = 0, 0, 0, []
        for v in T7_SPEEDS:
            for mu in sorted({0.05, 0.2, *LOW_MUS}):
                nom = t7_runs(R, v, mu, mode, 0)
                if not nom:
                    continue
                for which in (1, 2):
                    low = t7_runs(R, v, mu, mode, which)
                    if low:
                        total += 1
                        ok = low.slip < nom.slip and low.falls <= nom.falls
                        lower += ok
                        clear += ok and nom.slip - low.slip > max(nom.slip_sd, low.slip_sd)
                        detail.append(f"mu {mu:g} {v:g} m/s {[0.0, *FIXED_LOW][which]:+.2f} m: {low.slip:.3f} ± {low.slip_sd:.3f} "
                                      f"vs {nom.slip:.3f} ± {nom.slip_sd:.3f} cm")
        if total:
            word = "holds" if clear == total else "holds partly" if clear else "does not hold"
            parts.append(f"`{mode}`: a lower fixed CoM (policy, trot, mu <= 0.3, 1.5 and 2.0 m/s, pooled slip ± std over "
                         f"seeds) slips less and falls no more in {lower} of {total} cells, by more than the spread in "
                         f"{clear} ({word}; " + "; ".join(detail[:6]) + ("; ..." if len(detail) > 6 else "") + ")")
    heights = [t7_runs(R, 1.5, 1.0, "multiply", w) for w in (0, 1, 2)]
    if all(heights):
        # The body follows when it moves by at least 80 % of each lower offset (the adaptive
        # target's criterion); otherwise the table tests a slippery-floor cue, not a lower body.
        follows = all(heights[0].height - h.height >= 0.8 * -c for h, c in zip(heights[1:], FIXED_LOW))
        parts.append(("the body follows the command (at least 80 % of each offset)" if follows else
                      "the body follows the command only partly (less than 80 % of an offset)")
                     + ": base height on mu 1.0 at 1.5 m/s "
                     + ", ".join(f"{h.height:.4f} m at {c:+.2f}" for h, c in zip(heights, [0.0, *FIXED_LOW]))
                     + ("" if follows else " (the claim needs a policy that lowers its body)"))
    return "Claim 2 (lowering the CoM on low friction lowers foot slip at speed): " + (
        "; ".join(parts) if parts else "no Table 7 rows") + "."
