"""The leave-one-family-out tables of docs/robot-pretraining.md are what
``benchmarks/lofo_table.py`` renders from the results files (every cell after the labels)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from benchmarks.lofo_table import (
    cells,
    paired_representations,
    paired_tests,
    read_trials,
    wide_table,
)

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "robot-pretraining.md"
RESULTS = ROOT / "benchmarks" / "results"


def doc_table(header_start: str) -> list[list[str]]:
    """The rows (cells after the two label columns) of the doc's table whose header begins so."""
    lines = DOC.read_text(encoding="utf-8").splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(header_start))
    rows = []
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip("|").split("|")])
    return rows


def body(rows: list[list[str]], skip: int) -> list[list[str]]:
    return [r[skip:] for r in rows]


@pytest.mark.parametrize(("results", "representations", "header"), [
    ("lofo-active-trials.tsv", ["random", "tactile"],
     "| held-out family | trunk | yoto @5 |"),
    ("lofo-active-reference-trials.tsv", ["tactile"],
     "| held-out family | trunk | variance @9 |"),
    ("lofo-active-16x8-trials.tsv", ["tactile", "tactile-16x8"],
     "| held-out family | trunk | random @9 |"),
])
def test_each_lofo_table_is_rendered_from_its_trials(results, representations, header):
    trials = read_trials([RESULTS / results])
    summary = cells(trials[trials["representation"].isin(representations)])
    rendered = [[c.strip() for c in line.strip("|").split("|")]
                for line in wide_table(summary, representations).splitlines()]
    documented = doc_table(header)
    assert [r[0] for r in documented] == [r[0] for r in rendered]  # families, in order
    assert body(documented, 2) == body(rendered, 2)


def test_the_paired_table_is_rendered_from_the_reference_trials():
    trials = read_trials([RESULTS / "lofo-active-reference-trials.tsv"])
    summary = cells(trials)
    tests = paired_tests(trials, summary, "random")
    documented = doc_table("| representation | budget | strategy | layouts |")[2:]
    assert len(documented) == len(tests)
    for row, t in zip(documented, tests.itertuples(), strict=True):
        assert row[2].rstrip(" *") == t.strategy and row[2].endswith("*") == t.best
        assert row[3:] == [str(t.layouts), f"{t.accuracy:.3f}", f"{t.accuracy_against:.3f}",
                           f"{t.difference:+.3f} ({t.se:.3f})", f"{t.df:.1f}",
                           f"{t.p_fabrics:.3g}", f"{t.p_fabrics_holm:.3g}",
                           f"{t.wins} / {t.losses}", f"{t.p_mcnemar:.3g}"]


@pytest.mark.parametrize(("args", "message"), [
    (["no/such.tsv"], "no/such.tsv: no such file"),
    (["README.md"], "README.md: not a bench_lofo_active.py trials file (no column family"),
    ([str(RESULTS / "lofo-active-reference-trials.tsv"), "--paired-with", "nosuch"],
     "--paired-with: no trials of 'nosuch' (strategies: eig, eig:reference=choose, entropy"),
])
def test_lofo_table_refuses_bad_input_in_one_line(args, message, monkeypatch, capsys):
    import sys

    from benchmarks import lofo_table

    monkeypatch.chdir(ROOT)
    monkeypatch.setattr(sys, "argv", ["lofo_table.py", *args])
    with pytest.raises(SystemExit) as exit_:
        lofo_table.main()
    assert str(exit_.value).startswith(message) and "\n" not in str(exit_.value)
    assert capsys.readouterr().out == ""


def test_the_reference_touch_figures_of_the_text_are_the_trials():
    trials = read_trials([RESULTS / "lofo-active-reference-trials.tsv"])
    eig = trials[trials["strategy"] == "eig:reference=choose"]
    touches = eig.groupby(["budget", "family"])["reference_touches"].mean()
    mean = eig.groupby(["budget", "family"])["reference_touches"].mean().groupby("budget").mean()
    text = " ".join(DOC.read_text(encoding="utf-8").split())
    assert (f"**{mean[9]:.2f} of 9 and {mean[15]:.2f} of 15** (felt: "
            f"{touches[9, 'nonwoven']:.2f} and {touches[15, 'nonwoven']:.2f}; leno, the fewest: "
            f"{touches[9, 'mesh']:.2f} and {touches[15, 'mesh']:.2f})") in text
    at9 = eig[eig["budget"] == 9]
    once = at9[at9["reference_touches"] == 1]["correct"].mean()
    four_to_six = at9[at9["reference_touches"].between(4, 6)]["correct"].mean()
    assert (f"one reference touch were right {once:.0%} of the time at 9 touches, those with "
            f"4–6 reference touches {four_to_six:.0%}").replace("%", " %") in text


def test_the_readme_sentence_on_strategies_is_the_trials():
    trials = read_trials([RESULTS / "lofo-active-reference-trials.tsv"])
    summary = cells(trials)
    tests = paired_tests(trials, summary, "random")
    random = summary[summary["strategy"] == "random"].groupby("budget")["accuracy"].mean()
    best = tests[tests["best"]]  # the highest mean over families at each budget
    closest = best["difference"].abs().max()
    variance = tests[(tests["strategy"] == "variance") & (tests["budget"] == 9)].iloc[0]
    text = " ".join((ROOT / "README.md").read_text(encoding="utf-8").split())
    assert (f"Random scores {random[9]:.2f} at 9 touches and {random[15]:.2f} at 15"
            in text)
    assert f"within {100 * closest:.1f} points of it (McNemar p ≥ " \
           f"{np.floor(100 * best['p_mcnemar'].min()) / 100:.2f})" in text
    assert (f"Variance is {-100 * variance['difference']:.1f} points below "
            f"(p = {variance['p_mcnemar']:.1g})") in text


def test_the_readme_sentence_on_plda_tempered_is_its_trials():
    from benchmarks.plda_tables import TEMPERED_TRIALS, _tempered_trials

    assert TEMPERED_TRIALS.exists()
    means = cells(_tempered_trials()).groupby(["strategy", "budget"])["accuracy"].mean()
    text = " ".join((ROOT / "README.md").read_text(encoding="utf-8").split())
    assert (f"Random scores {means[('random', 9)]:.2f} at 9 touches and "
            f"{means[('random', 15)]:.2f} at 15, and `{{name: eig, reference: choose}}` "
            f"{means[('eig:reference=choose', 9)]:.2f} and "
            f"{means[('eig:reference=choose', 15)]:.2f}") in text
    # "not shown better with the fabric as the unit" than the default (Random's layouts)
    from benchmarks.plda_tables import MC_TRIALS, common_layouts

    both = read_trials([MC_TRIALS, TEMPERED_TRIALS])
    both = common_layouts(both[both["strategy"] == "random"], "representation")
    against = paired_representations(both, "tactile")
    against = against[against["representation"] == "plda-tempered"]
    assert len(against) == 2 and not ((against["difference"] > 0)
                                      & (against["p_fabrics"] < 0.05)).any()
    assert "it is not shown better with the fabric as the unit, so it stays opt-in" in text


FIVE = ["simclr-bg", "simclr-bg-aug", "simclr-bg-aug-lighting-wear", "simclr-bg-aug-lighting",
        "simclr-bg-aug-wear", "simclr-bg-16x8"]
FELT = ["simclr-bg", "simclr-bg-aug", "simclr-bg-aug-lighting", "simclr-bg-aug-wear"]


def doc_block(first_line: str) -> str:
    """The doc's table that starts with ``first_line``, as text."""
    lines = DOC.read_text(encoding="utf-8").splitlines()
    start = lines.index(first_line)
    end = next(i for i in range(start, len(lines) + 1)
               if i == len(lines) or not lines[i].startswith("|"))
    return "\n".join(lines[start:end])


def test_the_augmentation_probe_tables_are_rendered_from_their_probe_rows():
    from benchmarks.probe_table import read_probe, seed_probe_table, wide_probe_table

    probe = read_probe(RESULTS / "representations-probe-augment.tsv")
    five = wide_probe_table(probe[probe["representation"].isin(FIVE)], FIVE)
    assert doc_block(five.splitlines()[0]) == five
    felt = seed_probe_table(probe, "nonwoven", FELT)
    assert doc_block(felt.splitlines()[0]) == felt


def test_trunks_are_paired_per_strategy_on_the_layouts_both_played():
    import pandas as pd

    from benchmarks.lofo_table import paired_representations

    rows = []
    # B right where A is wrong on two layouts, the reverse on none; a third layout only A
    # played (not paired); by hand: 2 wins, 0 losses, exact McNemar p = 2 * 0.5**2 = 0.5
    for family, trial, a, b in (("knit", 1, 0, 1), ("knit", 2, 1, 1), ("mesh", 1, 0, 1),
                                ("mesh", 2, 1, 1), ("mesh", 3, 0, None)):
        for rep, correct in (("A", a), ("B", b)):
            if correct is not None:
                rows.append({"family": family, "representation": rep, "strategy": "random",
                             "trial": trial, "budget": 9, "correct": correct,
                             "comparisons": ",".join(f"{family}{4 * trial + k}"
                                                     for k in range(4))})
    tests = paired_representations(pd.DataFrame(rows), "A")
    assert len(tests) == 1
    t = tests.iloc[0]
    assert (t.representation, t.strategy, t.budget, t.layouts) == ("B", "random", 9, 4)
    assert (t.wins, t.losses, t.p_mcnemar) == (2, 0, 0.5)
    assert (t.accuracy, t.accuracy_against) == (1.0, 0.5)


def test_the_trunk_pairing_table_is_rendered_from_the_16x8_trials():
    from benchmarks.lofo_table import paired_representations, trunk_test_table

    trials = read_trials([RESULTS / "lofo-active-16x8-trials.tsv"])
    rendered = trunk_test_table(paired_representations(trials, "tactile"))
    assert doc_block(rendered.splitlines()[0]) == rendered


def _prose() -> str:
    return " ".join(DOC.read_text(encoding="utf-8").split())


def _span(values, scale: float = 100.0, digits: int = 1) -> str:
    low, high = min(values) * scale, max(values) * scale
    return f"{low:.{digits}f}–{high:.{digits}f}"


def test_the_trunk_recipe_prose_quotes_its_results():
    """The figures the augmentation and larger-set paragraphs quote, recomputed from the
    results files (the probe's means, felt's seeds, the paired active-task tests)."""
    from scipy.stats import mannwhitneyu

    from benchmarks.lofo_table import paired_representations
    from benchmarks.probe_table import read_probe

    text = _prose()
    probe = read_probe(RESULTS / "representations-probe-augment.tsv")
    means = probe[probe["representation"].isin(FIVE)].groupby(
        ["representation", "shots"])["accuracy"].mean().unstack()
    gap = means.loc["simclr-bg"] - means.drop(index=["simclr-bg", "simclr-bg-16x8"])
    # every augmented recipe under tactile-v1's: the spans at 1, 2, 3 touches, in points
    assert (gap > 0).all().all()
    assert f"by {_span(gap[1])} points at one touch" in text
    assert f"{_span(gap[2])} at two" in text
    assert f"{100 * gap[3].min():.2f}–{100 * gap[3].max():.1f} at three" in text
    larger = (means.loc["simclr-bg-16x8"] - means.loc["simclr-bg"]) * 100
    assert "+{:.1f} / +{:.1f} / +{:.1f} points".format(*larger) in text

    felt = probe[(probe["held_out"] == "nonwoven") & (probe["shots"] == 1)].set_index(
        "representation")["accuracy"]

    def seeds(recipe):
        return [felt[n] for n in felt.index if n == recipe or (n.startswith(recipe + "-t")
                and n.removeprefix(recipe + "-t").isdigit())]

    plain, wear = seeds("simclr-bg"), seeds("simclr-bg-aug") + seeds("simclr-bg-aug-wear")
    assert len(plain) == 4 and len(wear) == 8 and max(wear) < min(plain)
    assert f"gives {_span(wear, 1, 2)} at one touch" in text
    assert f"unaugmented trunks' {_span(plain, 1, 2)}" in text
    for recipe in ("simclr-bg-aug", "simclr-bg-aug-wear"):
        p = mannwhitneyu(seeds(recipe), plain, method="exact").pvalue
        assert f"p = {p:.3f} for each" in text

    trials = read_trials([RESULTS / "lofo-active-16x8-trials.tsv"])
    tests = paired_representations(trials, "tactile").sort_values(["budget", "strategy"])
    low, high = 100 * tests["difference"].min(), 100 * tests["difference"].max()
    assert low > 0 and f"+{low:.1f} to +{high:.1f} points" in text
    assert f"fabric-unit p = {tests['p_fabrics'].min():.2f}–{tests['p_fabrics'].max():.2f}" \
        in text
    significant = sorted(p for p in tests["p_mcnemar"] if p < 0.05)
    assert "McNemar p = " + ", ".join(f"{p:.3f}" for p in significant) in text


def test_the_gym_active_tables_are_rendered_from_their_trials():
    """docs/robot-gym.md's baseline tables are what bench_gym_active.py renders."""
    from benchmarks.bench_gym_active import MARKERS, render

    text = (ROOT / "docs" / "robot-gym.md").read_text(encoding="utf-8")
    start, end = MARKERS
    block = text.split(start, 1)[1].split(end, 1)[0]
    assert block.strip() == render(RESULTS / "gym-active-trials.tsv").strip()


def test_the_active_faces_strategies_score_what_tart_robot_run_scored():
    """bench_gym_active.py plays the strategies through the ap_gym face on the layouts and
    trial seeds bench_gym_policy.py ran through ``tart robot run``: their answers at 9
    and 15 touches, read from the prefix of one budget-15 episode, give its accuracies.

    Within one layout of 100: pile's Variance at 15 is 86 here and 85 in the older
    gym-policy file (2026-12-22); ``tart robot run`` rerun on those layouts on this
    branch scores 86, equal trial by trial to this file (both budgets), so the faces
    agree and a near-tie of the learner's floats broke the other way in that run."""
    import pandas as pd

    active = pd.read_csv(RESULTS / "gym-active-trials.tsv", sep="\t")
    run = pd.read_csv(RESULTS / "gym-policy-accuracy.tsv", sep="\t")
    differences = []
    for row in run[run["strategy"].isin(["variance", "random"])].itertuples():
        cell = active[(active["family"] == row.family) & (active["strategy"] == row.strategy)
                      & (active["budget"] == row.budget)]
        assert len(cell) == row.n == 100
        differences.append(int(cell["correct"].sum()) - round(row.accuracy * row.n))
    assert len(differences) == 8  # two families x two strategies x budgets 9 and 15
    assert sorted(differences) == [0] * 7 + [1]


def test_the_gym_active_table_refuses_a_missing_trials_file(tmp_path):
    from benchmarks.bench_gym_active import render

    with pytest.raises(SystemExit, match=r"none\.tsv: no such file \(run `evaluate` first\)"):
        render(tmp_path / "none.tsv")


def test_the_gym_active_text_quotes_its_trials():
    """The figures of docs/robot-gym.md's paragraph on the baseline, recomputed."""
    from benchmarks._tsv import read_rows
    from benchmarks.bench_gym_active import (
        EXPLORED,
        TABLE_BUDGETS,
        TRAINING,
        _shown,
        read_trials,
    )
    from benchmarks.lofo_table import cells

    trials = read_trials(RESULTS / "gym-active-trials.tsv")
    shown = _shown(trials[trials["budget"].isin(TABLE_BUDGETS)])
    tests = paired_tests(shown[shown["budget"] > 5], cells(shown), "random").set_index(
        ["budget", "strategy"])
    summary = cells(shown).groupby(["strategy", "budget"])["accuracy"].mean()
    at15, at9 = tests.loc[(15, "predictive-ppo")], tests.loc[(9, "predictive-ppo")]
    rows = read_rows(TRAINING)
    entropy = np.mean([float(r["entropy"]) for r in rows[-10:]])
    trained = np.mean([float(r["final_accuracy"]) for r in rows[-10:]])
    loss = trials.groupby("strategy")["loss"].mean()
    text = " ".join((ROOT / "docs" / "robot-gym.md").read_text(encoding="utf-8").split())
    assert (f"at 15 touches its answers are right **{at15.accuracy:.3f}** of the time against "
            f"Random's **{at15.accuracy_against:.3f}** on the same {at15.layouts} layouts "
            f"({at15.wins} wins, {at15.losses} losses; McNemar p = {at15.p_mcnemar:.1g}; with "
            f"the fabrics as units p = {at15.p_fabrics:.2g}, {at15.p_fabrics_holm:.2f} after "
            f"Holm's adjustment), at 9 touches {at9.accuracy:.3f} against "
            f"{at9.accuracy_against:.3f}") in text
    assert (f"the learner's own answer after the agent's touches scores "
            f"{tests.loc[(9, EXPLORED)].accuracy:.3f} at 9 and "
            f"{tests.loc[(15, EXPLORED)].accuracy:.3f} at 15") in text
    assert (f"the policy's entropy fell from {float(rows[0]['entropy']):.2f}, a uniform choice "
            f"of five objects, to {entropy:.2f} over its last 10 updates") in text
    assert np.log(5) == pytest.approx(float(rows[0]["entropy"]), abs=0.005)
    assert f"its answer at 15 touches was right {trained:.2f} of the time there" in text
    assert (f"it is right {summary['predictive-ppo', 5]:.2f} of the time (mean of families) "
            f"against YOTO's {summary['yoto', 5]:.2f}, and its mean loss per step is "
            f"{loss['predictive-ppo']:.3f} against Random's {loss['random']:.3f}") in text
    steps = int(rows[-1]["timesteps"])
    assert f"One seed, {steps:,} training steps" in text
