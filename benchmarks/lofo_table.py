"""The leave-one-family-out table: ``bench_lofo_active.py``'s trials as one wide table.

Run:  PYTHONPATH=. python benchmarks/lofo_table.py TRIALS.tsv [TRIALS.tsv ...]
          [--trials N] [--representations random,tactile,paper] [--paired-with random]
          [--out SUMMARY.tsv]

One row per held-out family and representation, one column per strategy and budget
(YOTO at 5, the others at each budget found), each cell the accuracy with its
jackknife SE over the family's fabrics (:func:`robot.training.probe.fabric_jackknife_se`) and,
where the cells of the table differ in size, the trial count. ``--trials N`` keeps the
first N layouts of every cell, so representations run on fewer layouts (the paper's
configuration) are compared on the same trials. The last rows are the mean over
families with the SE over families (the families are the independent samples).

``--paired-with random`` adds, per representation and budget, two paired tests of every
strategy against that one over the layouts both played (the strategies meet the same
layouts with the same seeds, so the trials are paired): the exact McNemar test, all
families pooled, a test for these fabrics (given the data set, each layout's seeds are
its own); and the test whose units are
the fabrics (:func:`robot.training.probe.paired_fabric_test`: the mean over families of
the paired difference, its SE from each family's jackknife over its fabrics, a t test on
Satterthwaite's degrees of freedom), with Holm's adjustment over the strategies tested at
that budget. It names the strategy with the highest mean over families (chosen after
the fact: Holm's adjustment covers testing every strategy, the choice of the best among
them is not otherwise corrected). ``--out`` writes the cells (and the tests) as TSV.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from robot.training.probe import fabric_jackknife_se, paired_fabric_test

STRATEGIES = ("yoto", "variance", "entropy", "random", "toptwo", "eig", "eig:reference=choose")
FAMILY_ORDER = ("woven", "knit", "pile", "nonwoven", "mesh")
KEY = ["family", "representation", "strategy", "trial", "budget"]


def read_trials(paths: list[Path]) -> pd.DataFrame:
    """The rows of every trials file (a trial in two files is counted once).

    A missing file, or one without the trial columns, is a one-line ``SystemExit``.
    """
    frames = []
    for path in paths:
        if not Path(path).is_file():
            raise SystemExit(f"{path}: no such file")
        frame = pd.read_csv(path, sep="\t")
        missing = [c for c in [*KEY, "correct", "comparisons"] if c not in frame]
        if missing:
            raise SystemExit(f"{path}: not a bench_lofo_active.py trials file "
                             f"(no column {', '.join(missing)})")
        frames.append(frame)
    return pd.concat(frames, ignore_index=True).drop_duplicates(KEY, keep="first")


def cells(trials: pd.DataFrame) -> pd.DataFrame:
    """Accuracy, jackknife SE and count per family, representation, strategy and budget
    (and the mean touches of the reference, where the trials record them)."""
    out = []
    for (family, rep, strategy, budget), g in trials.groupby(
            ["family", "representation", "strategy", "budget"]):
        fabrics = [set(c.split(",")) for c in g["comparisons"]]
        se = fabric_jackknife_se(g["correct"].to_numpy(), fabrics) if len(g) > 1 else np.nan
        row = {"family": family, "representation": rep, "strategy": strategy,
               "budget": int(budget), "trials": len(g),
               "accuracy": float(g["correct"].mean()), "se": float(se)}
        if "reference_touches" in g:
            row["reference_touches"] = float(g["reference_touches"].mean())
        out.append(row)
    return pd.DataFrame(out)


def reference_touch_breakdown(trials: pd.DataFrame) -> str:
    """For strategies that re-touch the reference: its mean touches per family, and the
    accuracy of the trials by how often they touched it (pooled over families)."""
    lines = []
    retouching = trials[trials.get("reference_touches", pd.Series(1, trials.index)) > 1]
    for (rep, strategy, budget), g in trials[trials["strategy"].isin(
            set(retouching["strategy"]))].groupby(["representation", "strategy", "budget"]):
        per_family = g.groupby("family")["reference_touches"].mean()
        bins = pd.cut(g["reference_touches"], [0, 1, 3, 6, np.inf],
                      labels=["1", "2-3", "4-6", "7+"])
        by_count = g.groupby(bins, observed=True)["correct"].agg(["mean", "size"])
        lines.append(f"  {rep} {strategy} @{budget}: reference touches per family "
                     + ", ".join(f"{f} {v:.2f}" for f, v in per_family.items())
                     + "; accuracy by reference touches "
                     + ", ".join(f"{b}: {r['mean']:.3f} (n={int(r['size'])})"
                                 for b, r in by_count.iterrows()))
    return "\n".join(["", "trials that re-touch the reference:", *lines]) if lines else ""


def mcnemar_exact(a: np.ndarray, b: np.ndarray) -> tuple[int, int, float]:
    """Discordant pairs (``a`` right and ``b`` wrong, the reverse) and the exact two-sided
    McNemar p: the binomial test of the first count among the discordant pairs at 1/2.

    >>> mcnemar_exact(np.array([1, 1, 1, 0]), np.array([0, 0, 1, 0]))  # 2 vs 0: p = 2 / 4
    (2, 0, 0.5)
    """
    from scipy.stats import binomtest

    wins, losses = int(np.sum((a == 1) & (b == 0))), int(np.sum((a == 0) & (b == 1)))
    p = binomtest(wins, wins + losses, 0.5).pvalue if wins + losses else 1.0
    return wins, losses, float(p)


def paired_tests(trials: pd.DataFrame, summary: pd.DataFrame, against: str) -> pd.DataFrame:
    """Every strategy against ``against`` per representation and budget, over the layouts
    (family, trial) both played: exact McNemar (pooled) and the fabric-unit t test, with
    Holm's adjustment of the latter over the strategies of that budget."""
    from pingouin import multicomp

    out = []
    for (rep, budget), g in trials.groupby(["representation", "budget"]):
        wide = g.pivot_table(index=["family", "trial"], columns="strategy", values="correct")
        if against not in wide:
            continue
        fabrics = g.drop_duplicates(["family", "trial"]).set_index(["family", "trial"])[
            "comparisons"]
        means = summary[(summary["representation"] == rep) & (summary["budget"] == budget)
                        ].groupby("strategy")["accuracy"].mean()
        others = [s for s in wide.columns if s != against]
        best = max(others, key=lambda s: means.get(s, -1.0)) if others else None
        rows = []
        for strategy in others:
            both = wide[[strategy, against]].dropna()
            wins, losses, p = mcnemar_exact(both[strategy].to_numpy(), both[against].to_numpy())
            clustered = paired_fabric_test(
                (both[strategy] - both[against]).to_numpy(),
                [set(fabrics.loc[key].split(",")) for key in both.index],
                [family for family, _ in both.index])
            rows.append({"representation": rep, "budget": int(budget), "strategy": strategy,
                         "against": against, "layouts": len(both),
                         "families": clustered["groups"],
                         "accuracy": float(both[strategy].mean()),
                         "accuracy_against": float(both[against].mean()),
                         "wins": wins, "losses": losses, "p_mcnemar": p,
                         "difference": clustered["difference"], "se": clustered["se"],
                         "df": clustered["df"], "p_fabrics": clustered["p"],
                         "best": strategy == best})
        if rows:
            _, holm = multicomp([r["p_fabrics"] for r in rows], method="holm")
            for r, adjusted in zip(rows, holm, strict=True):
                r["p_fabrics_holm"] = float(adjusted)
        out.extend(rows)
    return pd.DataFrame(out)


def paired_representations(trials: pd.DataFrame, against: str) -> pd.DataFrame:
    """Every representation against ``against`` per strategy and budget, over the layouts
    both played (the representations meet the same layouts with the same seeds):
    :func:`paired_tests` with the roles of representation and strategy swapped; Holm's
    adjustment runs over the representations tested at each strategy and budget."""
    swap = {"representation": "strategy", "strategy": "representation"}
    swapped = trials.rename(columns=swap)
    return paired_tests(swapped, cells(swapped), against).rename(columns=swap)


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


def trunk_test_table(tests: pd.DataFrame) -> str:
    """Markdown of :func:`paired_representations`' tests, a row per strategy and budget."""
    lines = ["| strategy | budget | representation | layouts | accuracy | against | "
             "difference (SE) | df | p (fabrics) | wins / losses | p McNemar |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for t in tests.sort_values(["budget", "strategy"]).itertuples():
        lines.append(f"| {t.strategy} | {t.budget} | {t.representation} | {t.layouts} | "
                     f"{t.accuracy:.3f} | {t.accuracy_against:.3f} | "
                     f"{t.difference:+.3f} ({t.se:.3f}) | {t.df:.1f} | {t.p_fabrics:.3g} | "
                     f"{t.wins} / {t.losses} | {t.p_mcnemar:.3g} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("trials_files", nargs="+", type=Path)
    parser.add_argument("--trials", type=int, help="keep the first N layouts of every cell")
    parser.add_argument("--representations", help="rows to show, in order (default: all)")
    parser.add_argument("--paired-with", help="strategy every other is tested against (McNemar)")
    parser.add_argument("--paired-trunks", metavar="REPRESENTATION",
                        help="also test every representation against this one, per strategy")
    parser.add_argument("--out", type=Path, help="write the cells (and tests) here as TSV")
    args = parser.parse_args()
    trials = read_trials(args.trials_files)
    if args.paired_with and args.paired_with not in set(trials["strategy"]):
        raise SystemExit(f"--paired-with: no trials of {args.paired_with!r} (strategies: "
                         f"{', '.join(sorted(set(trials['strategy'])))})")
    if args.trials:
        trials = trials[trials["trial"] <= args.trials]
    reps = (args.representations.split(",") if args.representations
            else sorted(trials["representation"].unique()))
    summary = cells(trials[trials["representation"].isin(reps)])
    print(wide_table(summary, reps))
    counts = sorted(summary["trials"].unique())
    print(f"\ntrials per cell: {', '.join(map(str, counts))}; families: "
          f"{summary['family'].nunique()}")
    if "reference_touches" in summary:
        touched = summary.dropna(subset=["reference_touches"]).groupby(
            ["representation", "strategy", "budget"])["reference_touches"].mean()
        print("\nmean touches of the reference (the initial one included), mean of families:")
        for (rep, strategy, budget), value in touched.items():
            print(f"  {rep} {strategy} @{budget}: {value:.2f}")
        print(reference_touch_breakdown(trials[trials["representation"].isin(reps)]))
    tests = pd.DataFrame()
    if args.paired_with:
        tests = paired_tests(trials[trials["representation"].isin(reps)], summary,
                             args.paired_with)
        print(f"\npaired against {args.paired_with} (accuracy: pooled over the layouts; "
              "difference: mean over families, SE from the jackknife over fabrics; "
              "* = highest mean over families, chosen after the fact):")
        print("| representation | budget | strategy | layouts | accuracy | "
              f"{args.paired_with} | difference (SE) | df | p (fabrics) | p Holm | "
              "wins / losses | p McNemar |")
        print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
        for t in tests.itertuples():
            print(f"| {t.representation} | {t.budget} | {t.strategy}{' *' if t.best else ''} | "
                  f"{t.layouts} | {t.accuracy:.3f} | {t.accuracy_against:.3f} | "
                  f"{t.difference:+.3f} ({t.se:.3f}) | {t.df:.1f} | {t.p_fabrics:.3g} | "
                  f"{t.p_fabrics_holm:.3g} | {t.wins} / {t.losses} | {t.p_mcnemar:.3g} |")
    if args.paired_trunks:
        if args.paired_trunks not in reps:
            raise SystemExit(f"--paired-trunks: no trials of {args.paired_trunks!r} "
                             f"(representations: {', '.join(reps)})")
        print(f"\npaired against the {args.paired_trunks} trunk (as above, per strategy):")
        print(trunk_test_table(paired_representations(
            trials[trials["representation"].isin(reps)], args.paired_trunks)))
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        summary.to_csv(args.out, sep="\t", index=False, float_format="%.4f")
        if len(tests):
            tests.to_csv(args.out.with_name(args.out.stem + "-mcnemar.tsv"), sep="\t",
                         index=False, float_format="%.4g")


if __name__ == "__main__":
    main()
