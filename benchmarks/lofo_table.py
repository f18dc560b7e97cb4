"""The leave-one-family-out table: ``bench_lofo_active.py``'s trials as one wide table.

Run:  PYTHONPATH=. python benchmarks/lofo_table.py TRIALS.tsv [TRIALS.tsv ...]
          [--trials N] [--representations random,tactile,paper]

One row per held-out family and representation, one column per strategy and budget
(YOTO at 5, the others at each budget found), each cell the accuracy with its
jackknife SE over the family's fabrics (:func:`robot.training.probe.fabric_jackknife_se`) and,
where the cells of the table differ in size, the trial count. ``--trials N`` keeps the
first N layouts of every cell, so representations run on fewer layouts (the paper's
configuration) are compared on the same trials. The last rows are the mean over
families with the SE over families (the families are the independent samples).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from robot.training.probe import fabric_jackknife_se

STRATEGIES = ("yoto", "variance", "entropy", "random", "toptwo")
FAMILY_ORDER = ("woven", "knit", "pile", "nonwoven", "mesh")
KEY = ["family", "representation", "strategy", "trial", "budget"]


def read_trials(paths: list[Path]) -> pd.DataFrame:
    """The rows of every trials file (a trial in two files is counted once)."""
    rows = pd.concat([pd.read_csv(p, sep="\t") for p in paths], ignore_index=True)
    return rows.drop_duplicates(KEY, keep="first")


def cells(trials: pd.DataFrame) -> pd.DataFrame:
    """Accuracy, jackknife SE and count per family, representation, strategy and budget."""
    out = []
    for (family, rep, strategy, budget), g in trials.groupby(
            ["family", "representation", "strategy", "budget"]):
        fabrics = [set(c.split(",")) for c in g["comparisons"]]
        se = fabric_jackknife_se(g["correct"].to_numpy(), fabrics) if len(g) > 1 else np.nan
        out.append({"family": family, "representation": rep, "strategy": strategy,
                    "budget": int(budget), "trials": len(g),
                    "accuracy": float(g["correct"].mean()), "se": float(se)})
    return pd.DataFrame(out)


def wide_table(summary: pd.DataFrame, representations: list[str]) -> str:
    """The markdown table (families x representations by strategy @ budget)."""
    columns = sorted({(s, b) for s, b in zip(summary["strategy"], summary["budget"],
                                              strict=True)},
                     key=lambda c: (STRATEGIES.index(c[0]) if c[0] in STRATEGIES else 99, c[1]))
    show_n = summary["trials"].nunique() > 1
    families = [f for f in FAMILY_ORDER if f in set(summary["family"])] + sorted(
        set(summary["family"]) - set(FAMILY_ORDER))
    lines = ["| held-out family | representation | "
             + " | ".join(f"{s} @{b}" for s, b in columns) + " |",
             "| --- | --- |" + " --- |" * len(columns)]
    index = summary.set_index(["family", "representation", "strategy", "budget"])
    for family in families:
        for rep in representations:
            row = []
            for s, b in columns:
                if (family, rep, s, b) not in index.index:
                    row.append("–")
                    continue
                c = index.loc[(family, rep, s, b)]
                row.append(f"{c['accuracy']:.2f} ({c['se']:.2f})"
                           + (f" n={int(c['trials'])}" if show_n else ""))
            lines.append(f"| {family} | {rep} | " + " | ".join(row) + " |")
    for rep in representations:
        row = []
        for s, b in columns:
            part = summary[(summary["representation"] == rep) & (summary["strategy"] == s)
                           & (summary["budget"] == b)]["accuracy"].to_numpy()
            row.append(f"{part.mean():.2f} ({part.std(ddof=1) / np.sqrt(len(part)):.2f})"
                       if len(part) > 1 else "–")
        lines.append(f"| mean of families (SE over families) | {rep} | " + " | ".join(row)
                     + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("trials_files", nargs="+", type=Path)
    parser.add_argument("--trials", type=int, help="keep the first N layouts of every cell")
    parser.add_argument("--representations", help="rows to show, in order (default: all)")
    args = parser.parse_args()
    trials = read_trials(args.trials_files)
    if args.trials:
        trials = trials[trials["trial"] <= args.trials]
    reps = (args.representations.split(",") if args.representations
            else sorted(trials["representation"].unique()))
    summary = cells(trials[trials["representation"].isin(reps)])
    print(wide_table(summary, reps))
    counts = sorted(summary["trials"].unique())
    print(f"\ntrials per cell: {', '.join(map(str, counts))}; families: "
          f"{summary['family'].nunique()}")


if __name__ == "__main__":
    main()
