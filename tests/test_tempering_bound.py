"""benchmarks/tempering_bound.py: Random's layouts, the one-rate oracle, and its results file."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from benchmarks import tempering_bound as bound
from benchmarks.plda_tables import TEMPERING_BOUND


def test_the_layouts_have_randoms_counts():
    fabrics = np.repeat([f"f{i}" for i in range(8)], 24)
    trials = bound.random_count_layouts(fabrics, 15, 3000, np.random.default_rng(4))
    for t in trials[:200]:
        counts = [len(c) for c in t.comparisons]
        assert sum(counts) == 14 and min(counts) >= 1
        assert len({fabrics[c[0]] for c in t.comparisons}) == 4  # four fabrics
        assert all(len(set(fabrics[c])) == 1 for c in t.comparisons)
        assert fabrics[t.reference] == fabrics[t.comparisons[t.match][0]]
        assert t.reference not in t.comparisons[t.match]
    # each comparison: 1 + Binomial(10, 1/4) touches (mean 3.5, variance 1.875)
    counts = np.array([[len(c) for c in t.comparisons] for t in trials])
    assert counts.mean() == pytest.approx(3.5, abs=0.03)
    assert counts.var() == pytest.approx(1.875, rel=0.06)
    matches = np.bincount([t.match for t in trials], minlength=4) / len(trials)
    assert np.allclose(matches, 0.25, atol=0.03)


def test_the_oracle_finds_the_rate_that_undoes_a_known_over_confidence():
    # evidence twice as sharp as the truth: the match is drawn from softmax(z) and the
    # evidence is 2 z, so the rate 1/2 gives the true probabilities back, and a calibrated
    # learner's best log score (and about its lowest ECE)
    rng = np.random.default_rng(3)
    z = rng.normal(0.0, 1.5, (6000, 4))
    p = np.exp(z) / np.exp(z).sum(axis=1, keepdims=True)
    match = np.array([rng.choice(4, p=row) for row in p])
    rates = np.exp(np.linspace(np.log(0.1), np.log(2.0), 27))
    found = bound.single_rate_oracle(2 * z, match, rates)
    assert found["best_score_rate"] == pytest.approx(0.5, rel=0.15)
    assert found["best_ece_rate"] == pytest.approx(0.5, rel=0.3)
    assert found["best_ece"] < 0.02
    # the true probabilities' mean log score, computed directly
    assert found["best_score_log_score"] == pytest.approx(
        np.mean(np.log(p[np.arange(len(match)), match])), abs=0.01)


def test_the_results_file_is_consistent():
    rows = pd.read_csv(TEMPERING_BOUND, sep="\t")
    assert set(rows["family"]) == {"woven", "knit", "pile", "nonwoven", "mesh"}
    assert sorted(set(rows["budget"])) == [9, 15] and (rows["layouts"] >= 600).all()
    # each oracle is the best of its own criterion over the same rates
    assert (rows["best_ece"] <= rows["best_score_ece"] + 1e-9).all()
    assert (rows["best_score_log_score"] >= rows["best_ece_log_score"] - 1e-9).all()
    # docs/robot-plda.md: the rates the trials choose are larger than the best one everywhere
    assert (rows["rate_geometric_mean"] > rows["best_score_rate"]).all()


@pytest.mark.parametrize(("args", "message"), [
    (["--layouts", "0"], "--layouts: must be at least 1, got 0"),
    (["--layouts", "many"], "--layouts: not a whole number: 'many'"),
    (["--families", "knit,velvet"], "--families: unknown family velvet (one of woven, knit"),
])
def test_a_bad_option_is_one_line_and_exit_2(args, message, monkeypatch, capsys):
    monkeypatch.setattr("sys.argv", ["tempering_bound.py", "--trunks", "nowhere", *args])
    with pytest.raises(SystemExit) as stopped:
        bound.main()
    assert stopped.value.code == 2
    assert message in capsys.readouterr().err.strip().splitlines()[-1]
