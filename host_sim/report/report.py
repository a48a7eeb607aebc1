#!/usr/bin/python3
"""quadfx-sim report: the paper's Tables 5-7 and Figures 4-8 from sweep rows, beside the paper.

usage: quadfx-sim report RESULTS... -o DIR [--no-series] [--codegen EXE] [--repo ROOT]
       quadfx-sim report RESULTS... --headline [--check README [--covered]]

RESULTS are rows files (JSON lines, optionally .gz) or folders holding them (every *.jsonl and
*.jsonl.gz below), from `quadfx-sim sweep`, GNU parallel or Slurm tasks: they are merged by cell
(the same cell twice is one row; two different rows for one cell are counted and the first is
kept). Writes DIR/README.md, the PNGs, DIR/decision_table_{multiply,average}.json (derived from
the Figure 7 grid) and, with --codegen, DIR/generated/<mode>/quadfx/weights/decision_table.hpp. Figures 5 and 6
are time series: the report runs those few cells itself (`--sim`, given by quadfx-sim) unless
--no-series. Uses the standard library and matplotlib.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "train"))
from decision_rule import format_table_json  # noqa: E402  (the codegen spec's layout, one writer)
from figures import fig5, fig6, fig7, fig8  # noqa: E402
from rows import FIXED_LOW, MODES, T7_MUS, LOW_MUS, Rows, fail, load_rows  # noqa: E402
from tables import compare_tables, derive_table, headline, table5, table6, table7  # noqa: E402
from verdicts import verdict_com, verdict_contact  # noqa: E402


def shipped_iterations(repo):
    """'N iterations' from the shipped policy's spec comment (the trainer writes it there)."""
    path = os.path.join(repo, "weights", "policy.spec.json")
    try:
        with open(path) as fh:
            m = re.search(r"(\d+) iterations", json.load(fh).get("comment", ""))
    except (OSError, ValueError) as e:
        fail(f"{path}: {e}")
    if not m:
        fail(f"{path}: the comment does not say how many iterations the policy trained")
    return f"{int(m.group(1)):,} iterations"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", nargs="+", help="rows files or folders")
    ap.add_argument("-o", "--out", help="report folder (required unless --headline)")
    ap.add_argument("--headline", action="store_true",
                    help="print the headline table (Table 7, both combine modes) and stop")
    ap.add_argument("--check", metavar="FILE",
                    help="with --headline: exit 1 unless FILE (a README) holds the table verbatim")
    ap.add_argument("--covered", action="store_true",
                    help="with --check: check only the table's lines the rows cover in full (no 'no rows' cell), "
                         "each verbatim in FILE; at least one (a headline cell regenerated from a few cells)")
    ap.add_argument("--sim", help="quadfx-sim (given by `quadfx-sim report`)")
    ap.add_argument("--no-series", action="store_true", help="leave out Figures 5 and 6 (they run the simulator)")
    ap.add_argument("--codegen", help="quadfx-codegen: emit the derived decision tables' headers into OUT/generated/")
    ap.add_argument("--repo", default=os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")),
                    help="repository root (weights/, host_sim/train/results/)")
    args = ap.parse_args()
    rows, nfiles, conflicts = load_rows(args.results)
    if not rows:
        fail("no rows in " + ", ".join(args.results))
    if args.check and not args.headline:
        fail("--check goes with --headline (it checks a README's headline table)")
    if args.covered and not args.check:
        fail("--covered goes with --check")
    R = Rows(rows, args.repo)
    if args.headline:
        text = headline(R)
        if args.check and args.covered:
            with open(args.check) as fh:
                readme = fh.read().splitlines()
            lines = [ln for ln in text.splitlines()[2:] if "no rows" not in ln]
            missing = [ln for ln in lines if ln not in readme]
            if not lines:
                fail(f"the rows ({', '.join(args.results)}) cover no line of the headline table in full")
            if missing:
                print("\n".join(missing))
                fail(f"{args.check} does not hold the {len(missing)} of {len(lines)} headline line(s) above "
                     f"(made from {', '.join(args.results)})")
            print(f"quadfx-sim report: {args.check} holds the {len(lines)} headline line(s) the rows cover:")
            print("\n".join(lines))
        elif args.check:
            with open(args.check) as fh:
                if text not in fh.read():
                    print(text, end="")
                    fail(f"{args.check} does not hold the headline table above (made from {', '.join(args.results)})")
            print(f"quadfx-sim report: {args.check} holds the headline table")
        else:
            print(text, end="")
        return
    if not args.out:
        fail("-o/--out is required (the report folder)")
    os.makedirs(args.out, exist_ok=True)
    md, v5 = [], {}
    sections = []

    sections.append("## Table 5: contact agreement, binary vs tanh (mu 1.0: `average` = `multiply`)\n\n"
                    "On mu 1.0 both combine modes give the effective coefficient 1.0, so one table (run `average`) "
                    "stands for both. Fraction of (sample, foot) pairs whose measured contact (normal force > 1 N) "
                    "equals the desired one (C > 0.5), mean ± std over seeds; the paper's figure in brackets (its "
                    "benchmark controller). Trot at 3 Hz, the other gaits at 4 Hz.\n\n" + table5(R, "average", args.repo, v5))
    for mode in MODES:
        sections.append(f"## Table 6: four gaits, mu 0.05, 1.5 m/s (`{mode}`)\n\n"
                        "Foot slip: pooled over every stance of every seed ± std over seeds (the paper's ± in brackets). "
                        "CoM height change: the offset the controller commanded. 'no (0)': the policy at the nominal "
                        "height.\n\n" + table6(R, mode))
    for mode in MODES:
        sections.append(f"## Table 7: trot, speeds x frictions, adaptive vs fixed CoM height (`{mode}`)\n\n"
                        f"Fixed offsets 0, {FIXED_LOW[0]:+.2f} and {FIXED_LOW[1]:+.2f} m stand for the paper's 0, -0.2 and "
                        "-0.4 m (a larger, unnamed robot; this one stands 0.30 m high and its policy was trained on "
                        "-0.10 .. +0.03 m).\n\n" + table7(R, mode, T7_MUS))
    sections.append("## Physically low friction: trot, mu 0.1 - 0.3, `multiply` (beyond the paper)\n\n"
                    "Coulomb coefficients at the foot (the paper's `average` floors never go below an effective 0.5).\n\n"
                    + table7(R, "multiply", LOW_MUS, paper=False))

    figs = []
    # Figure 4: the shipped training run's reward curves (committed by regenerate-weights.sh).
    results_dir = os.path.join(args.repo, "host_sim", "train", "results")
    for run in ["policy", "gaits", "duty", "touchdown", "com"]:
        src = os.path.join(results_dir, f"reward_curves_{run}.png")
        if os.path.isfile(src):
            shutil.copyfile(src, os.path.join(args.out, f"fig4_reward_curves_{run}.png"))
            figs.append(f"![Figure 4, {run} stage](fig4_reward_curves_{run}.png)")
    fig_text = ["## Figure 4: reward curves of the shipped training run\n\n"
                "The runs of `host_sim/train/regenerate-weights.sh` (policy, gaits, duty, touchdown, com), drawn by "
                "`host_sim/train/plot_rewards.py` from each stage's progress.csv (training has no friction combine "
                "mode of its own: its floors are `multiply`).\n\n" + "\n".join(figs) + "\n"]

    if args.sim and not args.no_series:
        with tempfile.TemporaryDirectory(prefix="quadfx-report-") as tmp:
            fig5(args.sim, tmp, os.path.join(args.out, "fig5_contact_sequences.png"), args.repo)
            for mode in MODES:
                fig6(args.sim, tmp, mode, os.path.join(args.out, f"fig6_low_friction_{mode}.png"))
        fig_text.append("## Figure 5: contact sequences, binary vs tanh\n\n![Figure 5](fig5_contact_sequences.png)\n")
        fig_text.append("## Figure 6: four gaits on mu 0.05 over time\n\n" +
                        "\n".join(f"![Figure 6, {m}](fig6_low_friction_{m}.png)" for m in MODES) + "\n")
    else:
        fig_text.append("## Figures 5 and 6\n\nNot drawn (--no-series).\n")

    derived_text = []
    shipped_path = os.path.join(args.repo, "weights", "decision_table.json")
    shipped = json.load(open(shipped_path)) if os.path.isfile(shipped_path) else None
    for mode in MODES:
        d = derive_table(R, mode)
        if d is None:
            derived_text.append(f"## Figure 7 and the decision table (`{mode}`)\n\nNo fixed-height grid rows.\n")
            continue
        spec = d[0]
        path = os.path.join(args.out, f"decision_table_{mode}.json")
        with open(path + ".tmp", "w") as fh:
            fh.write(format_table_json(spec))
        os.replace(path + ".tmp", path)
        fig7(R, mode, d, os.path.join(args.out, f"fig7_grid_{mode}.png"))
        text = (f"## Figure 7 and the decision table (`{mode}`)\n\n![Figure 7, {mode}](fig7_grid_{mode}.png)\n\n"
                f"`decision_table_{mode}.json`: offsets {', '.join(f'{h:+g}' for h in d[4])} m tried.")
        if shipped:
            cmp_md, same, both = compare_tables(spec, shipped)
            text += (f" Derived offset per cell by the rule of the shipped table (`host_sim/train/decision_rule.py`); "
                     "in brackets the shipped `weights/decision_table.json`, the same rule on its own sweep (multiply "
                     f"floors; its `comment` gives the sweep): {same} of {both} shared cells agree.\n\n" + cmp_md)
        if d[1]:
            text += "\n" + "\n".join(f"- {n}" for n in d[1]) + "\n"
        if args.codegen:
            gen = os.path.join(args.out, "generated", mode)
            proc = subprocess.run([args.codegen, "generate", path, "-o", gen], capture_output=True, text=True)
            text += (f"\n`quadfx-codegen generate` emitted `generated/{mode}/quadfx/weights/decision_table.hpp`.\n" if proc.returncode == 0
                     else f"\nquadfx-codegen refused the table: {proc.stderr.strip()}\n")
        derived_text.append(text)
    f8 = []
    for mode in MODES:
        if fig8(R, mode, os.path.join(args.out, f"fig8_friction_{mode}.png")):
            f8.append(f"![Figure 8, {mode}](fig8_friction_{mode}.png)")
    fig_text.append("## Figure 8: motion over friction, mean ± std over seeds\n\n" + ("\n".join(f8) or "No rows.") + "\n")

    head = ["# quadfx against the paper: Tables 5-7, Figures 4-8", "",
            verdict_contact(v5), "", verdict_com(R), "",
            f"Made by `quadfx-sim report` from {len(rows)} rows ({nfiles} files"
            + (f"; {conflicts} cells had two different rows, the first kept" if conflicts else "") + "). "
            "Every figure is labelled with its friction combine mode: `average` is the paper's setting (PhysX's "
            "default, (mu_ground + 1.0) / 2, never below 0.5), `multiply` the Coulomb coefficient. Table 5's "
            "policies live in `weights/contact/<schedule>/seed<N>/`: one recipe and budget for both schedules "
            "(`host_sim/report/train-contact-policies.sh`: the first two stages of the shipped recipe, 725 "
            "iterations, 4.5 M samples, training seeds 1 and 2); a row says \"not trained yet\" until its folder "
            "holds a policy.safetensors. The shipped policy (`weights/`, tanh, "
            f"{shipped_iterations(args.repo)}) is shown beside them and left out of the verdict.", ""]
    md = head + sections + derived_text + fig_text
    path = os.path.join(args.out, "README.md")
    with open(path + ".tmp", "w") as fh:
        fh.write("\n".join(md))
    os.replace(path + ".tmp", path)
    print(f"quadfx-sim report: wrote {path} ({len(rows)} rows)", file=sys.stderr)


if __name__ == "__main__":
    main()
