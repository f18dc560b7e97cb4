"""docs/robot-plda.md's tables are what benchmarks/plda_tables.py renders from the results files,
and the figures its text quotes are the results files' own."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from benchmarks import plda_tables as tables
from benchmarks.calibration import expected_calibration_error

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"


@pytest.mark.recorded  # the page was rendered on one CPU: checked again on the second path
@pytest.mark.parametrize("name", sorted(tables.SECTIONS))
def test_each_table_of_the_page_is_what_the_script_renders(name):
    assert tables.page_block(name) == tables.SECTIONS[name]().strip("\n"), (
        f"docs/robot-plda.md's {name} table differs from its results: run "
        f"PYTHONPATH=. python benchmarks/plda_tables.py --write --only {name}")


def test_rewriting_replaces_only_the_block_between_the_markers(tmp_path):
    page = tmp_path / "page.md"
    start, end = tables.markers("ceiling")
    page.write_text(f"# t\n{start}\nold\n{end}\nafter\n", encoding="utf-8")
    assert tables.rewrite("ceiling", "| a |\n", page) is True
    assert page.read_text() == f"# t\n{start}\n| a |\n{end}\nafter\n"
    assert tables.rewrite("ceiling", "| a |", page) is False
    page.write_text("no markers\n", encoding="utf-8")
    with pytest.raises(SystemExit, match="needs its two markers"):
        tables.page_block("ceiling", page)


def test_the_calibration_error_by_hand():
    # bins of width 0.1: {0.35 x2} right 1 of 2 -> |0.5 - 0.35|; {0.95 x3} right 3 -> 0.05
    confidence = np.array([0.35, 0.35, 0.95, 0.95, 0.95])
    correct = np.array([1, 0, 1, 1, 1])
    assert expected_calibration_error(confidence, correct) == pytest.approx(
        2 / 5 * 0.15 + 3 / 5 * 0.05)
    # one bin holding everything is |accuracy - mean confidence|
    assert expected_calibration_error(confidence, correct, bins=1) == pytest.approx(
        abs(0.8 - confidence.mean()))


def test_the_ceiling_file_holds_every_family_rule_and_count():
    ceiling = pd.read_csv(RESULTS / "ceiling.tsv", sep="\t")
    assert set(ceiling["family"]) == {"woven", "knit", "pile", "nonwoven", "mesh"}
    for family, g in ceiling.groupby("family"):
        oracle = g[g["rule"] == "oracle"]
        assert sorted(oracle["reference_touches"]) == [1, 2, 3, 5], family
        for rule in ("nearest-centroid", "plda", "plda-tempered"):
            part = g[g["rule"] == rule]
            assert sorted(part["comparison_touches"].astype(int)) == [1, 2, 4, 8], family
        assert (g["layouts"] >= 2000).all() and (g["fabrics"] == 8).all()


def _simulated(sharpness: float, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Trials whose match is drawn from softmax(z), while the learner reports
    softmax(sharpness * z): over-confident by a temperature of ``sharpness``."""
    rng = np.random.default_rng(seed)
    z = rng.normal(0.0, 1.5, (n, 4))
    truth = np.exp(z) / np.exp(z).sum(axis=1, keepdims=True)
    match = np.array([rng.choice(4, p=row) for row in truth])
    reported = np.exp(sharpness * z)
    return reported / reported.sum(axis=1, keepdims=True), match


def test_the_fitted_temperature_undoes_a_known_over_confidence():
    from benchmarks.calibration import fit_temperature, temper

    reported, match = _simulated(2.0, 4000, seed=1)
    t = fit_temperature(reported, match)
    assert t == pytest.approx(2.0, rel=0.1)  # softmax(2z)^(1/2) is softmax(z), the truth
    # a calibrated learner keeps T = 1, and tempering keeps every answer
    calibrated, match1 = _simulated(1.0, 4000, seed=2)
    assert fit_temperature(calibrated, match1) == pytest.approx(1.0, rel=0.1)
    assert (temper(reported, t).argmax(axis=1) == reported.argmax(axis=1)).all()


def test_a_familys_temperature_is_fitted_on_the_other_families_only():
    from benchmarks.calibration import P, cross_fitted_temperature, fit_temperature

    frames, fitted = [], {}
    for family, sharpness, seed in (("a", 3.0, 3), ("b", 1.0, 4), ("c", 1.0, 5)):
        reported, match = _simulated(sharpness, 600, seed)
        frame = pd.DataFrame(reported, columns=P)
        frame["comparisons"] = "f0,f1,f2,f3"
        frame["reference"] = [f"f{m}" for m in match]
        frames.append(frame.assign(family=family, representation="plda", strategy="random",
                                   budget=9))
        fitted[family] = (reported, match)
    cells = cross_fitted_temperature(pd.concat(frames, ignore_index=True)).set_index("family")
    # a's T comes from b and c (calibrated: about 1), never from a's own over-confidence
    others = (np.concatenate([fitted["b"][0], fitted["c"][0]]),
              np.concatenate([fitted["b"][1], fitted["c"][1]]))
    assert cells.loc["a", "temperature"] == pytest.approx(fit_temperature(*others), rel=1e-3)
    assert cells.loc["a", "temperature"] == pytest.approx(1.0, rel=0.15)
    assert cells.loc["a", "ece_tempered"] > 0.1  # so a stays over-confident
    assert cells.loc["b", "temperature"] > 1.2  # b's fit sees a's over-confidence


def test_the_touch_count_run_replayed_the_committed_trials():
    # the counts table's trials are Random's committed trials played again (same layouts,
    # seeds and learners) with each comparison's touch count recorded: same answers, same
    # posteriors, so its table describes the trials of the calibration table
    keys = ["family", "representation", "strategy", "trial", "budget"]
    again = pd.read_csv(tables.COUNTS_TRIALS, sep="\t")
    committed = pd.concat([pd.read_csv(path, sep="\t") for path in (
        tables.PLDA_TRIALS, tables.ADAPTIVE_TRIALS, tables.TEMPERED_TRIALS)])
    both = again.merge(committed, on=keys, suffixes=("", "_committed"))
    assert len(both) == len(again) == 3 * 5 * 200 * 2  # 3 learners, 5 families, 200, 9/15
    for column in ("correct", "p_1", "p_2", "p_3", "p_4", "reference_touches"):
        assert np.allclose(both[column], both[f"{column}_committed"], atol=2e-6), column
    # each budget's touches: one of the reference, one of each comparison and the rest
    touches = again[["t_1", "t_2", "t_3", "t_4"]]
    assert (touches.min(axis=1) >= 1).all()
    assert (touches.sum(axis=1) + again["reference_touches"] == again["budget"]).all()


def test_answers_by_the_match_touches_by_hand():
    from benchmarks.calibration import by_match_touches

    # three trials of one cell: the match (the reference's position) touched 1, 5 and 1
    # times; 5 counts as "4 or more"; the first is right at 0.6, the others wrong at 0.5, 0.9
    rows = pd.DataFrame({
        "family": "f", "representation": "r", "strategy": "s", "budget": 9,
        "reference": ["a", "b", "c"], "comparisons": "a,b,c,d",
        "p_1": [0.6, 0.5, 0.9], "p_2": [0.2, 0.3, 0.05], "p_3": [0.1, 0.1, 0.03],
        "p_4": [0.1, 0.1, 0.02],
        "t_1": [1, 1, 2], "t_2": [2, 5, 2], "t_3": [3, 1, 1], "t_4": [2, 1, 3]})
    cells = by_match_touches(rows).set_index("match_touches")
    assert cells.loc[1, "trials"] == 2 and cells.loc[1, "share"] == pytest.approx(2 / 3)
    assert cells.loc[1, "accuracy"] == 0.5 and cells.loc[1, "confidence"] == pytest.approx(0.75)
    assert cells.loc[4, "trials"] == 1 and cells.loc[4, "accuracy"] == 0.0
    with pytest.raises(SystemExit, match="--touch-counts"):
        by_match_touches(rows.drop(columns=["t_1"]))
