"""The tables of docs/robot-plda.md, rendered from the committed results files.

Run:  PYTHONPATH=. python benchmarks/plda_tables.py [--write]

Each table of the page sits between ``<!-- plda_tables:<name>:start -->`` and
``<!-- plda_tables:<name>:end -->``; :data:`SECTIONS` renders each from its results file
under ``benchmarks/results/`` alone (nothing is measured here). ``--write`` rewrites the
page's blocks; without it the script prints them. ``tests/test_plda_tables.py`` keeps the
page equal to what this renders.

- ``priors``: ``plda-prior-selection.tsv`` (``bench_plda_priors.py``);
- ``ceiling``: ``ceiling.tsv`` (``bench_ceiling.py``) beside the ``plda`` trials of
  ``lofo-active-plda-trials.tsv`` (``bench_lofo_active.py --representations plda``);
- ``gaps``: ``ceiling-gaps.tsv`` (``bench_ceiling.py --strategies``);
- ``strategies``, ``paired``: the ``plda`` trials, as ``lofo_table.py`` renders them;
- ``learners``: ``plda`` against MC dropout on the same layouts
  (``lofo-active-calibration-trials.tsv``: MC dropout's Random with its posteriors);
- ``calibration``: both, and ``plda-adaptive``'s Random trials
  (``lofo-active-plda-adaptive-trials.tsv``), through ``calibration.py``;
- ``temperature``: both, temperature-scaled with ``T`` fitted on the other families;
- ``adaptive``: ``plda-adaptive``'s trials (``lofo-active-plda-adaptive-trials.tsv``): its
  strategies, each against Random, its Random against ``plda``'s, and each strategy's gap
  to its k-matched ceiling (``ceiling-gaps-adaptive.tsv``, ``bench_ceiling.py
  --representation plda-adaptive``);
- ``counts``: Random's trials of ``plda``, ``plda-adaptive`` and ``plda-tempered`` again, with each
  comparison's touch count (``lofo-active-touch-counts-trials.tsv``, ``bench_lofo_active.py
  --touch-counts``), by the touches of the match's comparison;
- ``spread``: ``touch-spread.tsv`` (``touch_spread.py``): how a held-out fabric's touches
  spread in the prior's coordinates;
- ``balanced``: ``plda-adaptive`` with the ``balanced`` strategy
  (``lofo-active-plda-adaptive-balanced-trials.tsv``), its ECE and its paired test against
  Random;
- ``tempered``: ``plda-tempered``'s trials (``lofo-active-plda-tempered-trials.tsv``): its
  strategies, each against Random on it and against the same strategy on
  ``plda-adaptive``, and each strategy's gap to its k-matched ceiling
  (``ceiling-gaps-tempered.tsv``);
- ``tempered_calibration``: the ECE of ``plda-tempered``'s answers per family and strategy,
  each beside the mean ECE a calibrated learner with the same confidences shows by chance,
  on the 200 layouts of ``tempered`` and on 600
  (``lofo-active-plda-tempered-calibration-trials.tsv``);
- ``tempering_bound``: ``tempering-bound.tsv`` (``tempering_bound.py``): ``plda-tempered``'s
  ECE with Random's touch counts beside the ECE of the one learning rate a family that
  calibrates it best, an oracle;
- ``verdict``: the answers the page gives, from the same files and
  ``robot-round-latency.tsv`` (``bench_robot.py --out``).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

from benchmarks.calibration import (
    by_match_touches,
    calibration_cells,
    calibration_table,
    cross_fitted_temperature,
    match_touches_table,
)
from benchmarks.lofo_table import (
    FAMILY_ORDER,
    cells,
    paired_representations,
    paired_tests,
    read_trials,
    trunk_test_table,
    wide_table,
)

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
PAGE = ROOT / "docs" / "robot-plda.md"
PLDA_TRIALS = RESULTS / "lofo-active-plda-trials.tsv"
MC_TRIALS = RESULTS / "lofo-active-calibration-trials.tsv"
ADAPTIVE_TRIALS = RESULTS / "lofo-active-plda-adaptive-trials.tsv"
ADAPTIVE_GAPS = RESULTS / "ceiling-gaps-adaptive.tsv"
COUNTS_TRIALS = RESULTS / "lofo-active-touch-counts-trials.tsv"
SPREAD = RESULTS / "touch-spread.tsv"
BALANCED_TRIALS = RESULTS / "lofo-active-plda-adaptive-balanced-trials.tsv"
TEMPERED_TRIALS = RESULTS / "lofo-active-plda-tempered-trials.tsv"
TEMPERED_GAPS = RESULTS / "ceiling-gaps-tempered.tsv"
TEMPERED_CALIBRATION_TRIALS = RESULTS / "lofo-active-plda-tempered-calibration-trials.tsv"
TEMPERING_BOUND = RESULTS / "tempering-bound.tsv"
"""``plda-tempered``'s Random and eig:reference=choose on 600 layouts a family (the first 200
those of ``TEMPERED_TRIALS``): the ECE with a lower sampling floor."""
GRID = ["dims", "shrinkage", "nu", "spread"]


def _families(values: pd.Series) -> list[str]:
    present = set(values)
    return [f for f in FAMILY_ORDER if f in present] + sorted(present - set(FAMILY_ORDER))


def _fmt_nu(value: float) -> str:
    return "∞" if math.isinf(float(value)) else f"{float(value):g}"


def priors() -> str:
    """Per leave-one-family-out trunk: the chosen hyper-parameters and their scores on the
    training families left out in turn, beside the best Gaussian (``nu = inf``, ``kappa = 1``)."""
    table = pd.read_csv(RESULTS / "plda-prior-selection.tsv", sep="\t")
    table["nu"] = table["nu"].astype(float)
    lines = ["| held-out family (the trunk's) | coordinates | shrinkage | nu | kappa | "
             "log score | accuracy | Gaussian, kappa 1: log score | accuracy |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for held in _families(table["held_out"][table["held_out"] != "none"]):
        mine = table[table["held_out"] == held]
        means = mine.groupby(GRID)[["log_score", "accuracy"]].mean()
        chosen = mine[mine["chosen"] == 1].iloc[0]
        best = means.loc[tuple(chosen[k] for k in GRID)]
        gauss = means.xs((math.inf, 1.0), level=("nu", "spread"))
        g = gauss.loc[gauss["log_score"].idxmax()]
        lines.append(f"| {held} | {int(chosen['dims'])} | {chosen['shrinkage']:g} | "
                     f"{_fmt_nu(chosen['nu'])} | {chosen['spread']:g} | "
                     f"{best['log_score']:.3f} | {best['accuracy']:.3f} | "
                     f"{g['log_score']:.3f} | {g['accuracy']:.3f} |")
    return "\n".join(lines)


def common_layouts(trials: pd.DataFrame, by: str) -> pd.DataFrame:
    """The trials of the layouts that every value of ``by`` (strategy or representation)
    played in that family, so a family's cells meet the same layouts.

    >>> t = pd.DataFrame({"family": ["a"] * 3, "strategy": ["x", "x", "y"],
    ...                   "trial": [1, 2, 1]})
    >>> common_layouts(t, "strategy")["trial"].tolist()
    [1, 1]
    """
    kept = []
    for _, g in trials.groupby("family", sort=False):
        played = g.groupby(by)["trial"].agg(lambda t: set(t.tolist()))
        common = set.intersection(*played.tolist())
        kept.append(g[g["trial"].isin(common)])
    return pd.concat(kept) if kept else trials


def _plda_trials() -> pd.DataFrame:
    return common_layouts(read_trials([PLDA_TRIALS]), "strategy")


def _plda_cells() -> pd.DataFrame:
    return cells(_plda_trials())


def ceiling() -> str:
    """Per family: the oracle at k reference touches, nearest centroid, ``plda`` and
    ``plda-tempered`` at n touches a comparison, and ``plda``'s Random and best strategy at 9
    and 15 touches."""
    table = pd.read_csv(RESULTS / "ceiling.tsv", sep="\t")
    table = table.drop_duplicates(["family", "rule", "comparison_touches",
                                   "reference_touches"], keep="last")
    active = _plda_cells()
    active = active[active["representation"] == "plda"]
    means = active.groupby(["strategy", "budget"])["accuracy"].mean()
    best = {b: means.xs(b, level="budget").drop("random", errors="ignore").idxmax()
            for b in (9, 15)}
    lines = ["| held-out family | oracle, k = 1 / 2 / 3 / 5 | nearest centroid, n = 1 / 2 / 4 / 8 "
             "| plda, n = 1 / 2 / 4 / 8 | plda-tempered, n = 1 / 2 / 4 / 8 | plda: yoto @5 | "
             f"plda: random @9 / @15 | plda: {best[9]} @9 / {best[15]} @15 |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    rows = {}
    for family in _families(table["family"]):
        t = table[table["family"] == family]

        def rule(name: str, column: str, t: pd.DataFrame = t) -> list[float]:
            part = t[t["rule"] == name].copy()
            part["key"] = pd.to_numeric(part[column], errors="coerce")
            return part.sort_values("key")["accuracy"].tolist()

        a = active[active["family"] == family].set_index(["strategy", "budget"])["accuracy"]
        rows[family] = [rule("oracle", "reference_touches"),
                        rule("nearest-centroid", "comparison_touches"),
                        rule("plda", "comparison_touches"),
                        rule("plda-tempered", "comparison_touches"),
                        [a.get(("yoto", 5), np.nan)],
                        [a.get(("random", 9), np.nan), a.get(("random", 15), np.nan)],
                        [a.get((best[9], 9), np.nan), a.get((best[15], 15), np.nan)]]
    mean = [list(np.mean([rows[f][i] for f in rows], axis=0)) for i in range(7)]
    for label, values in [*rows.items(), ("mean of the families", mean)]:
        lines.append(f"| {label} | " + " | ".join(
            " / ".join(f"{v:.2f}" for v in part) for part in values) + " |")
    return "\n".join(lines)


def gaps(path: Path = RESULTS / "ceiling-gaps.tsv") -> str:
    """Per strategy and budget (mean of the families): accuracy, reference touches, the
    k-matched ceiling of its own trials and the gap (``bench_ceiling.py --gaps-out``)."""
    table = pd.read_csv(path, sep="\t")
    per_family = table.groupby(["strategy", "budget", "family"]).agg(
        accuracy=("correct", "mean"), ceiling=("ceiling", "mean"),
        reference=("reference_touches", "mean"))
    mean = per_family.groupby(["strategy", "budget"]).mean()
    lines = ["| strategy | budget | accuracy | reference touches | k-matched ceiling | gap |",
             "| --- | --- | --- | --- | --- | --- |"]
    from benchmarks.lofo_table import STRATEGIES

    order = sorted(mean.index, key=lambda sb: (sb[1], STRATEGIES.index(sb[0])
                                                if sb[0] in STRATEGIES else 99, sb[0]))
    for strategy, budget in order:
        r = mean.loc[(strategy, budget)]
        lines.append(f"| {strategy} | {budget} | {r['accuracy']:.3f} | {r['reference']:.2f} | "
                     f"{r['ceiling']:.3f} | {r['accuracy'] - r['ceiling']:+.3f} |")
    return "\n".join(lines)


def strategies() -> str:
    """The ``plda`` trials as ``lofo_table.py`` renders them (families by strategy @ budget)."""
    return wide_table(_plda_cells(), ["plda"])


def paired() -> str:
    """Every strategy on ``plda`` against Random, as ``lofo_table.py --paired-with random``."""
    return _paired_with_random(_plda_trials())


def _paired_with_random(trials: pd.DataFrame) -> str:
    tests = paired_tests(trials, cells(trials), "random")
    lines = ["| budget | strategy | layouts | accuracy | random | difference (SE) | df | "
             "p (fabrics) | p Holm | wins / losses | p McNemar |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for t in tests.itertuples():
        lines.append(f"| {t.budget} | {t.strategy}{' *' if t.best else ''} | {t.layouts} | "
                     f"{t.accuracy:.3f} | {t.accuracy_against:.3f} | "
                     f"{t.difference:+.3f} ({t.se:.3f}) | {t.df:.1f} | {t.p_fabrics:.3g} | "
                     f"{t.p_fabrics_holm:.3g} | {t.wins} / {t.losses} | {t.p_mcnemar:.3g} |")
    return "\n".join(lines)


def _both() -> pd.DataFrame:
    """Random's trials with both learners, on the layouts both played."""
    trials = read_trials([PLDA_TRIALS, MC_TRIALS])
    return common_layouts(trials[trials["strategy"] == "random"], "representation")


def learners() -> str:
    """``plda`` against MC dropout (``tactile``) on the same layouts and seeds, Random."""
    trials = _both()
    trials = trials[trials["strategy"] == "random"]
    summary = wide_table(cells(trials), ["tactile", "plda"])
    tests = paired_representations(trials, "tactile")
    return summary + "\n\n" + trunk_test_table(tests[tests["representation"] == "plda"])


def _random_trials() -> pd.DataFrame:
    """Every Random trial of both learners (calibration is each learner's own: all its
    layouts count, the cells say how many)."""
    trials = read_trials([PLDA_TRIALS, MC_TRIALS, ADAPTIVE_TRIALS, TEMPERED_TRIALS])
    return trials[trials["strategy"] == "random"]


def calibration() -> str:
    """ECE (accuracy / mean confidence, layouts) of Random's answers, each learner, per
    family."""
    trials = _random_trials()
    return calibration_table(calibration_cells(trials),
                             ["tactile", "plda", "plda-adaptive", "plda-tempered"], "random",
                             [9, 15])


def temperature() -> str:
    """ECE of Random's answers at ``T = 1`` and after temperature scaling with ``T`` fitted on
    the other four families (:func:`benchmarks.calibration.cross_fitted_temperature`), per
    family, both learners; the last row the mean over the families."""
    fits = cross_fitted_temperature(_random_trials())
    reps, budgets = ["plda", "tactile"], [9, 15]
    index = fits.set_index(["family", "representation", "budget"])
    header = ["held-out family"] + [f"{'MC dropout' if r == 'tactile' else r} @{b}"
                                    for r in reps for b in budgets]
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    for family in _families(fits["family"]):
        row = []
        for r in reps:
            for b in budgets:
                if (family, r, b) not in index.index:
                    row.append("–")
                    continue
                c = index.loc[(family, r, b)]
                row.append(f"{c['ece']:.3f} → {c['ece_tempered']:.3f} "
                           f"(T {c['temperature']:.2f})")
        lines.append(f"| {family} | " + " | ".join(row) + " |")
    means = fits.groupby(["representation", "budget"])[["ece", "ece_tempered"]].mean()
    lines.append("| mean of the families | " + " | ".join(
        f"{means.loc[(r, b), 'ece']:.3f} → {means.loc[(r, b), 'ece_tempered']:.3f}"
        if (r, b) in means.index else "–" for r in reps for b in budgets) + " |")
    return "\n".join(lines)


TARGETS = {9: 0.90, 15: 0.93}
"""Issue 35's targets for the best strategy (mean of the families) at 9 and 15 touches."""


def verdict() -> str:
    """The page's answers, each from the tables above: the best strategy against the
    targets and the ceiling, the best gain over Random with its paired tests, and the ECE."""
    trials = _plda_trials()
    summary = cells(trials)
    plda = summary[summary["representation"] == "plda"]
    families = _families(plda["family"])
    means = plda.groupby(["strategy", "budget"])["accuracy"].mean()
    counts = plda.groupby(["strategy", "budget"])["trials"]
    ceiling_table = pd.read_csv(RESULTS / "ceiling.tsv", sep="\t")
    oracle = ceiling_table[ceiling_table["rule"] == "oracle"].groupby(
        "reference_touches")["accuracy"].mean()
    low, high = int(plda["trials"].min()), int(plda["trials"].max())
    lines = [f"- Families: {', '.join(families)} ({len(families)}); layouts per family and "
             f"cell: {low if low == high else f'{low} to {high}'}, every strategy on the same "
             "layouts with the same seeds."]
    for budget, target in TARGETS.items():
        at = means.xs(budget, level="budget")
        best = at.idxmax()
        n = counts.sum().xs(budget, level="budget")[best]
        lines.append(f"- At {budget} touches the best strategy on `plda` is {best}, "
                     f"{at[best]:.3f} (mean of the families, {n} layouts in all; the target "
                     f"{target:.2f} is {'met' if at[best] >= target else 'not met'}); "
                     f"Random {at.get('random', np.nan):.3f}; the oracle's ceiling with one "
                     f"reference touch {oracle.get(1, np.nan):.3f}.")
    few = ceiling_table[ceiling_table["rule"] != "oracle"].copy()
    few["n"] = pd.to_numeric(few["comparison_touches"])
    few = few.groupby(["rule", "n"])["accuracy"].mean()
    lines.append("- What holds it back, measured (the ceiling table, means of the families): "
                 "with every comparison fabric's touch distribution known, one reference "
                 f"touch gives {oracle.get(1, np.nan):.3f}; seeing only n touches of each "
                 "comparison and one reference touch, `plda` gives " + " / ".join(
                     f"{few.get(('plda', n), np.nan):.3f}" for n in (1, 2, 4, 8))
                 + ", `plda-tempered` " + " / ".join(
                     f"{few.get(('plda-tempered', n), np.nan):.3f}" for n in (1, 2, 4, 8))
                 + " and nearest centroid " + " / ".join(
                     f"{few.get(('nearest-centroid', n), np.nan):.3f}" for n in (1, 2, 4, 8))
                 + " at n = 1 / 2 / 4 / 8. Nine touches are about two of each comparison: "
                 "the loss is in learning four unseen fabrics from about two touches each "
                 "(a strategy only moves those touches between the comparisons).")
    lines.append(_gain_over_random(trials, "plda"))
    for learner, learner_trials in (
            ("plda-adaptive", common_layouts(read_trials([ADAPTIVE_TRIALS]), "strategy")),
            ("plda-tempered", _tempered_trials())):
        lines += _best_strategy_lines(learner_trials, learner)
        lines.append(_gain_over_random(learner_trials, learner))
    paired_learners = paired_representations(_both(), "tactile")
    paired_learners = paired_learners[paired_learners["representation"] == "plda"]
    if len(paired_learners):
        lines.append("- `plda` against MC dropout (Random's trials, the layouts both played): "
                     + "; ".join(f"@{int(r.budget)} {r.accuracy:.3f} vs {r.accuracy_against:.3f}"
                                 f" ({r.difference:+.3f}, SE {r.se:.3f}, p {r.p_fabrics:.3g} "
                                 f"with the fabric as the unit, {int(r.layouts)} layouts)"
                                 for r in paired_learners.itertuples())
                     + ".")
    adaptive_random = read_trials([MC_TRIALS, ADAPTIVE_TRIALS])
    adaptive_random = common_layouts(adaptive_random[adaptive_random["strategy"] == "random"],
                                     "representation")
    against_mc = paired_representations(adaptive_random, "tactile")
    against_mc = against_mc[against_mc["representation"] == "plda-adaptive"]
    if len(against_mc):
        lines.append("- `plda-adaptive` against MC dropout (Random's trials, the layouts both "
                     "played): " + "; ".join(
                         f"@{int(r.budget)} {r.accuracy:.3f} vs {r.accuracy_against:.3f} "
                         f"({r.difference:+.3f}, SE {r.se:.3f}, p {r.p_fabrics:.3g} with the "
                         f"fabric as the unit, {int(r.layouts)} layouts)"
                         for r in against_mc.itertuples()) + ".")
    tempered_random = read_trials([MC_TRIALS, TEMPERED_TRIALS])
    tempered_random = common_layouts(tempered_random[tempered_random["strategy"] == "random"],
                                     "representation")
    against_mc = paired_representations(tempered_random, "tactile")
    against_mc = against_mc[against_mc["representation"] == "plda-tempered"]
    wins = 0
    if len(against_mc):
        lines.append("- `plda-tempered` against MC dropout (Random's trials, the layouts both "
                     "played): " + "; ".join(
                         f"@{int(r.budget)} {r.accuracy:.3f} vs {r.accuracy_against:.3f} "
                         f"({r.difference:+.3f}, SE {r.se:.3f}, p {r.p_fabrics:.3g} with the "
                         f"fabric as the unit, {int(r.layouts)} layouts)"
                         for r in against_mc.itertuples()) + ".")
        wins = int(((against_mc["difference"] > 0) & (against_mc["p_fabrics"] < 0.05)).sum())
    default = ("plda-tempered wins at both budgets: it is to become the default"
               if wins == 2 else
               "the default learner stays MC dropout, and `plda`, `plda-adaptive` and "
               f"`plda-tempered` are opt-in (`plda-tempered` wins with p < 0.05, the fabric "
               f"as the unit, at {wins} of the 2 budgets)")
    lines.append("- A new learner becomes the default only if it wins on these families at "
                 f"both budgets: {default}.")
    ece = calibration_cells(_random_trials())
    ece = ece[ece["family"] != "all"]
    for rep, label in (("plda", "plda"), ("plda-adaptive", "plda-adaptive"),
                       ("plda-tempered", "plda-tempered"), ("tactile", "MC dropout")):
        mine = ece[ece["representation"] == rep]
        if len(mine):
            worst = mine.loc[mine["ece"].idxmax()]
            lines.append(f"- ECE of {label} (Random's answers, per family and budget): "
                         f"{mine['ece'].min():.3f} to {mine['ece'].max():.3f} (the largest "
                         f"{worst['family']} @{int(worst['budget'])}); "
                         f"{int((mine['ece'] <= 0.05).sum())} of {len(mine)} cells at most "
                         "0.05; a perfectly calibrated learner with the same confidences and "
                         "counts would show "
                         f"{mine['ece_calibrated'].min():.3f} to "
                         f"{mine['ece_calibrated'].max():.3f} by chance (simulated).")
    for where, strategies, source in (
            ("", CALIBRATION_STRATEGIES[1:], _tempered_trials()),
            (", 600 layouts a family", CALIBRATION_STRATEGIES,
             read_trials([TEMPERED_CALIBRATION_TRIALS]))):
        for strategy in strategies:
            mine = calibration_cells(source[source["strategy"] == strategy])
            mine = mine[mine["family"] != "all"]
            worst = mine.loc[mine["ece"].idxmax()]
            lines.append(f"- ECE of plda-tempered ({strategy}'s answers{where}, per family and "
                         f"budget): {mine['ece'].min():.3f} to {mine['ece'].max():.3f} (the "
                         f"largest {worst['family']} @{int(worst['budget'])}); "
                         f"{int((mine['ece'] <= 0.05).sum())} of {len(mine)} cells at most "
                         "0.05; a perfectly calibrated learner with the same confidences would "
                         f"show {mine['ece_calibrated'].min():.3f} to "
                         f"{mine['ece_calibrated'].max():.3f} by chance (simulated).")
    lines.append(_tempering_bound_line())
    latency = pd.read_csv(RESULTS / "robot-round-latency.tsv", sep="\t")
    last = latency[latency["round"] == 20].drop_duplicates(["configuration", "strategy"],
                                                          keep="last")
    cpu, wall = last[last["strategy"] == "cpu"], last[last["strategy"] != "cpu"]
    if len(cpu):
        lines.append("- A round's learner work (`bench_robot.py --cpu`: one new touch "
                     "observed, update, predict; CPU seconds on one torch thread, which the "
                     "machine's load does not change; median over rounds 1-20, and the "
                     "slowest round): " + "; ".join(
                         f"{r.configuration} {r.median_s:.3f} s (slowest {r.max_s:.3f} s)"
                         for r in cpu.itertuples()) + ".")
    if len(wall):
        lines.append("- Round latency at round 20, wall clock (`bench_robot.py`, median over "
                     f"{int(wall['trials'].min())} synthetic trials of 25 touches, and the "
                     f"slowest trial's; {int(wall['threads'].iloc[0])} torch threads, load "
                     f"average {wall['load_1min'].max():.1f} on the machine's cores; where the "
                     "load exceeds the cores only the ratio carries): " + "; ".join(
                         f"{r.configuration} with {r.strategy} {r.median_s:.3f} s "
                         f"(slowest {r.max_s:.3f} s)" for r in wall.itertuples()) + ".")
    return "\n".join(lines)


def _best_strategy_lines(trials: pd.DataFrame, learner: str) -> list[str]:
    """The verdict's lines on ``learner``'s best strategy at each budget against the target."""
    means = cells(trials).groupby(["strategy", "budget"])["accuracy"].mean()
    lines = []
    for budget, target in TARGETS.items():
        at = means.xs(budget, level="budget")
        best = at.idxmax()
        lines.append(f"- On `{learner}` ({', '.join(sorted(set(at.index)))} run) the best "
                     f"strategy at {budget} touches is {best}, {at[best]:.3f} (the target "
                     f"{target:.2f} is {'met' if at[best] >= target else 'not met'}); Random "
                     f"{at.get('random', np.nan):.3f}.")
    return lines


def _gain_over_random(trials: pd.DataFrame, learner: str) -> str:
    """The verdict's line on the largest gain over Random at 9 touches on ``learner``."""
    tests = paired_tests(trials, cells(trials), "random")
    top = tests[tests["budget"] == 9].sort_values("difference", ascending=False).iloc[0]
    big = top["difference"] >= 0.03
    fabrics = len({(f, c) for f, cs in zip(trials["family"], trials["comparisons"],
                                           strict=True) for c in cs.split(",")})

    def verdict_for(p: float) -> str:
        return "shown" if big and p < 0.05 else "not shown"

    return (f"- On `{learner}`, against Random at 9 touches the largest gain is "
            f"{top['strategy']}'s, {top['difference']:+.3f} (mean of the families' paired "
            f"differences, SE {top['se']:.3f}). A gain of 3 points at p < 0.05 is "
            f"{verdict_for(top['p_mcnemar'])} with the layout as the unit (exact McNemar over "
            f"the {int(top['layouts'])} paired layouts, {int(top['wins'])} wins / "
            f"{int(top['losses'])} losses, p {top['p_mcnemar']:.3g}: a claim about these "
            f"{fabrics} fabrics) and {verdict_for(top['p_fabrics'])} with the fabric as the "
            f"unit (p {top['p_fabrics']:.3g} on {top['df']:.1f} df, Holm over the strategies "
            f"{top['p_fabrics_holm']:.3g}: a claim about other fabrics of these families).")


def adaptive() -> str:
    """``plda-adaptive``'s strategies (families by strategy @ budget), each against Random on
    it, and its Random against ``plda``'s on the same layouts and seeds."""
    trials = common_layouts(read_trials([ADAPTIVE_TRIALS]), "strategy")
    summary = wide_table(cells(trials), ["plda-adaptive"])
    both = read_trials([PLDA_TRIALS, ADAPTIVE_TRIALS])
    both = common_layouts(both[both["strategy"] == "random"], "representation")
    tests = paired_representations(both, "plda")
    return (summary + "\n\n" + _paired_with_random(trials) + "\n\n"
            + trunk_test_table(tests[tests["representation"] == "plda-adaptive"]) + "\n\n"
            + gaps(ADAPTIVE_GAPS))


def counts() -> str:
    """Random's answers by how many touches the match's comparison had (all families
    pooled): accuracy / mean confidence (trials), ``plda``, ``plda-adaptive`` and
    ``plda-tempered``."""
    return match_touches_table(by_match_touches(read_trials([COUNTS_TRIALS])),
                               ["plda", "plda-adaptive", "plda-tempered"], "random", [9, 15])


def balanced() -> str:
    """``plda-adaptive`` with the ``balanced`` strategy (the least-touched comparison next):
    the ECE of its answers per family beside the mean ECE a perfectly calibrated learner
    with the same confidences shows by chance (``calibrated_ece``), and its accuracy against
    Random's on the same layouts."""
    trials = read_trials([ADAPTIVE_TRIALS, BALANCED_TRIALS])
    trials = common_layouts(trials[trials["strategy"].isin(["random", "balanced"])],
                            "strategy")
    ece = calibration_cells(trials[trials["strategy"] == "balanced"]).set_index(
        ["family", "budget"])
    lines = ["| held-out family | ECE @9 (a calibrated learner's) | accuracy / confidence @9 | "
             "ECE @15 (a calibrated learner's) | accuracy / confidence @15 |",
             "| --- | --- | --- | --- | --- |"]
    for family in [f for f in FAMILY_ORDER if f in set(ece.index.get_level_values(0))]:
        row = []
        for budget in (9, 15):
            c = ece.loc[(family, budget)]
            row += [f"{c['ece']:.3f} ({c['ece_calibrated']:.3f})",
                    f"{c['accuracy']:.2f} / {c['confidence']:.2f} (n={int(c['trials'])})"]
        label = "all families pooled" if family == "all" else family
        lines.append(f"| {label} | " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n\n" + _paired_with_random(trials)


def _tempered_trials() -> pd.DataFrame:
    return common_layouts(read_trials([TEMPERED_TRIALS]), "strategy")


def tempered() -> str:
    """``plda-tempered``'s strategies (families by strategy @ budget), each against Random on
    it, each against the same strategy on ``plda-adaptive`` (same layouts and seeds), and each
    strategy's gap to the k-matched ceiling of its own trials."""
    trials = _tempered_trials()
    both = read_trials([ADAPTIVE_TRIALS, TEMPERED_TRIALS])
    shared = set(trials["strategy"]) & set(both.loc[both["representation"] == "plda-adaptive",
                                                    "strategy"])
    both = common_layouts(both[both["strategy"].isin(shared)], "representation")
    tests = paired_representations(both, "plda-adaptive")
    return (wide_table(cells(trials), ["plda-tempered"]) + "\n\n"
            + _paired_with_random(trials) + "\n\n"
            + trunk_test_table(tests[tests["representation"] == "plda-tempered"]) + "\n\n"
            + gaps(TEMPERED_GAPS))


CALIBRATION_STRATEGIES = ["random", "eig:reference=choose"]
"""The strategies whose answers ``tempered_calibration`` shows: Random (the counts as they
fall) and the best strategy (several reference touches)."""


def tempered_calibration() -> str:
    """The ECE of ``plda-tempered``'s answers per family, budget and strategy, each beside the
    mean ECE a perfectly calibrated learner with the same confidences shows by chance
    (``calibrated_ece``), with accuracy / mean confidence: on the 200 layouts a family every
    strategy played, then on the 600 of ``TEMPERED_CALIBRATION_TRIALS``."""
    return (_ece_by_strategy(_tempered_trials()) + "\n\n"
            + _ece_by_strategy(read_trials([TEMPERED_CALIBRATION_TRIALS])))


def _ece_by_strategy(trials: pd.DataFrame) -> str:
    header = ["held-out family"] + [f"{s} @{b}: ECE (a calibrated learner's), accuracy / "
                                    "confidence" for s in CALIBRATION_STRATEGIES
                                    for b in (9, 15)]
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    table = {s: calibration_cells(trials[trials["strategy"] == s]).set_index(
        ["family", "budget"]) for s in CALIBRATION_STRATEGIES}
    families = [f for f in FAMILY_ORDER
                if f in set(table["random"].index.get_level_values(0))] + ["all"]
    for family in families:
        row = []
        for s in CALIBRATION_STRATEGIES:
            for b in (9, 15):
                c = table[s].loc[(family, b)]
                row.append(f"{c['ece']:.3f} ({c['ece_calibrated']:.3f}), {c['accuracy']:.2f} / "
                           f"{c['confidence']:.2f}")
        label = "all families pooled" if family == "all" else family
        lines.append(f"| {label} | " + " | ".join(row) + " |")
    return "\n".join(lines)


def spread() -> str:
    """Per family: how many directions a fabric's touches vary along, how much the squared
    distance to a fabric's mean varies and how its mean falls with ``n``, each beside what
    independent prior coordinates would give (``touch_spread.py``)."""
    rows = pd.read_csv(SPREAD, sep="\t")
    lines = ["| held-out family | d | directions a fabric varies along (min-max) | "
             "independent coordinates | CV of the squared distance, within a fabric / over "
             "the family | independent coordinates | mean at n = 2 / 4 / 8, one touch = 1 | "
             "independent coordinates |", "|" + " --- |" * 8]
    for family in [f for f in FAMILY_ORDER if f in set(rows["family"])]:
        r = rows[rows["family"] == family].set_index("n")
        one = r.loc[1]
        means = " / ".join(f"{r.loc[n, 'mean_vs_one']:.2f}" for n in (2, 4, 8))
        model = " / ".join(f"{r.loc[n, 'model_mean_vs_one']:.2f}" for n in (2, 4, 8))
        lines.append(f"| {family} | {int(one['dims'])} | {one['participation_ratio']:.1f} "
                     f"({one['participation_ratio_min']:.1f}-{one['participation_ratio_max']:.1f})"
                     f" | {one['model_participation_ratio']:.1f} | "
                     f"{one['cv_within_fabric']:.2f} / {one['cv']:.2f} | {one['model_cv']:.2f} | "
                     f"{means} | {model} |")
    return "\n".join(lines)


def tempering_bound() -> str:
    """Per family and budget: ``plda-tempered``'s ECE and log score with Random's touch
    counts, then the one learning rate of the whole family with the best log score and the
    one with the lowest ECE, each chosen on the layouts it is scored on
    (``tempering_bound.py``)."""
    rows = pd.read_csv(TEMPERING_BOUND, sep="\t")
    lines = ["| held-out family | touches | layouts | plda-tempered: ECE (a calibrated "
             "learner's), log score | its rates (geometric mean) | one rate, best log score: "
             "rate, ECE, log score | one rate, lowest ECE: rate, ECE, log score |",
             "|" + " --- |" * 7]
    for family in [f for f in FAMILY_ORDER if f in set(rows["family"])]:
        for r in rows[rows["family"] == family].sort_values("budget").itertuples():
            lines.append(f"| {family} | {r.budget} | {r.layouts} | {r.ece:.3f} "
                         f"({r.ece_calibrated:.3f}), {r.log_score:.3f} | "
                         f"{r.rate_geometric_mean:.3f} | {r.best_score_rate:.3f}, "
                         f"{r.best_score_ece:.3f}, "
                         f"{r.best_score_log_score:.3f} | {r.best_ece_rate:.3f}, "
                         f"{r.best_ece:.3f}, {r.best_ece_log_score:.3f} |")
    return "\n".join(lines)


def _tempering_bound_line() -> str:
    """The verdict's line on what one learning rate a family could do at best."""
    rows = pd.read_csv(TEMPERING_BOUND, sep="\t")
    over = rows[rows["best_ece"] > 0.05]
    named = ", ".join(f"{r.family} @{r.budget} {r.best_ece:.3f}" for r in over.itertuples())
    above = (f"above it: {named}; there the model's confidences are misplaced in a way no "
             "single learning rate mends" if len(over) else "none above it")
    ratio = rows["rate_geometric_mean"] / rows["best_score_rate"]
    return (f"- What holds plda-tempered's calibration back with Random's counts "
            f"(`tempering_bound.py`, {int(rows['layouts'].min())} layouts a family and "
            f"budget drawn as Random plays them): its ECE there is {rows['ece'].min():.3f} to "
            f"{rows['ece'].max():.3f} ({int((rows['ece'] <= 0.05).sum())} of {len(rows)} "
            "cells at most 0.05); the one learning rate a family that gives the lowest ECE, "
            "chosen knowing the answers (an oracle), reaches at most 0.05 in "
            f"{int((rows['best_ece'] <= 0.05).sum())} of {len(rows)} cells ({above}). The "
            "rates the trials choose are, as a geometric mean, "
            f"{ratio.min():.1f} to {ratio.max():.1f} times the rate of the best log score.")


SECTIONS: dict[str, Callable[[], str]] = {
    "priors": priors, "ceiling": ceiling, "gaps": gaps, "strategies": strategies,
    "paired": paired, "learners": learners, "calibration": calibration,
    "temperature": temperature, "adaptive": adaptive, "counts": counts, "spread": spread,
    "balanced": balanced, "tempered": tempered, "tempered_calibration": tempered_calibration,
    "tempering_bound": tempering_bound, "verdict": verdict}


def markers(name: str) -> tuple[str, str]:
    return f"<!-- plda_tables:{name}:start -->", f"<!-- plda_tables:{name}:end -->"


def page_block(name: str, page: Path = PAGE) -> str:
    """The text between a section's markers on the page (a missing marker: ``SystemExit``)."""
    text = page.read_text(encoding="utf-8")
    start, end = markers(name)
    if start not in text or end not in text:
        raise SystemExit(f"{page}: the {name} table needs its two markers ({start} ... {end})")
    return text.split(start, 1)[1].split(end, 1)[0].strip("\n")


def rewrite(name: str, block: str, page: Path = PAGE) -> bool:
    """Replace a section's block on the page; whether the page changed."""
    text = page.read_text(encoding="utf-8")
    start, end = markers(name)
    head, rest = text.split(start, 1)
    _, tail = rest.split(end, 1)
    new = f"{head}{start}\n{block.strip(chr(10))}\n{end}{tail}"
    if new == text:
        return False
    page.write_text(new, encoding="utf-8")
    return True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="rewrite the page's blocks")
    parser.add_argument("--only", help="one section")
    args = parser.parse_args()
    for name, render in SECTIONS.items():
        if args.only and name != args.only:
            continue
        block = render()
        if args.write:
            print(f"{name}: {'rewritten' if rewrite(name, block) else 'unchanged'}")
        else:
            print(f"## {name}\n{block}\n")


if __name__ == "__main__":
    main()
