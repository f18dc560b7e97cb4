"""Accuracy: Wilson and Clopper–Pearson intervals, binomial test, mean ± SD across agents."""

from __future__ import annotations

import pandas as pd
import pytest

from analysis.accuracy import accuracy, binomial_test, participant_accuracy, wilson_ci
from analysis.report.tables import fmt_percent

from .conftest import frame, trial


def test_wilson_reference_values():
    # R: binom::binom.confint(18, 20, methods = "wilson"); prop.test(214, 320, correct = FALSE)
    assert wilson_ci(18, 20) == pytest.approx((0.6989663547715128, 0.972133518786232),
                                              abs=1e-12)
    assert wilson_ci(214, 320) == pytest.approx((0.6154476451, 0.7180488763), abs=1e-10)


def test_binomial_reference_values():
    # R: binom.test(20, 100, p = 0.25)
    r = binomial_test(20, 100, p=0.25)
    assert r["p_val"] == pytest.approx(0.2983720970096, abs=1e-12)
    assert (r["cp_low"], r["cp_high"]) == pytest.approx(
        (0.1266555521019559, 0.2918426890886281), abs=1e-12)
    # R: binom.test(214, 320)$conf.int (Clopper–Pearson)
    r = binomial_test(214, 320)
    assert (r["cp_low"], r["cp_high"]) == pytest.approx((0.6142351025, 0.7201061366), abs=1e-10)


def test_group_mean_and_sd_are_across_agents_not_trials():
    # By hand: agent a 3/4 correct, agent b 1/2 -> mean 0.625, SD sqrt(2)*0.125 = 0.1767767,
    # pooled 4/6.
    rows = [trial("a", i, c) for i, c in enumerate([1, 1, 1, 0], start=1)]
    rows += [trial("b", i, c) for i, c in enumerate([1, 0], start=1)]
    acc = accuracy(frame(rows))
    row = acc.iloc[0]
    assert row["group"] == "humans"
    assert (row["n_units"], row["n_trials"], row["n_correct"]) == (2, 6, 4)
    assert row["mean"] == pytest.approx(0.625)
    assert row["sd"] == pytest.approx(0.17677669529663687)
    assert row["pooled"] == pytest.approx(4 / 6)
    assert acc_ddof0(rows) == pytest.approx(0.125)


def acc_ddof0(rows):
    return float(accuracy(frame(rows), ddof=0)["sd"].iloc[0])


def test_matched_robot_run_has_one_unit_per_participant():
    rows = [trial("01", 1, 1), trial("02", 1, 0)]
    rows += [trial("var", 1, 1, kind="robot", strategy="variance", matched_to="01", trial=1),
             trial("var", 1, 0, kind="robot", strategy="variance", matched_to="02", trial=2)]
    acc = accuracy(frame(rows)).set_index("group")
    assert acc.loc["variance", "n_units"] == 2
    assert acc.loc["variance", "sd"] == pytest.approx(0.7071067811865476)  # SD of (1, 0)
    assert list(acc.index) == ["humans", "variance"]


def test_single_agent_has_no_sd():
    acc = accuracy(frame([trial("a", 1, 1), trial("a", 2, 0)]))
    assert pd.isna(acc["sd"].iloc[0])


def test_participant_table():
    rows = [trial("02", 1, 1, n_touches=6), trial("02", 2, 1, n_touches=8),
            trial("01", 1, 0, n_touches=5)]
    parts = participant_accuracy(frame(rows))
    assert parts["participant"].tolist() == ["01", "02"]
    assert parts["accuracy"].tolist() == [0.0, 1.0]
    assert parts["mean_touches"].tolist() == [5.0, 7.0]


@pytest.mark.parametrize(("k", "text"), [(214, "66.88%"), (288, "90.00%"), (282, "88.13%"),
                                         (286, "89.38%"), (258, "80.63%")])
def test_paper_percentages_round_half_up(k, text):
    # The paper's Table II prints k/320 rounded half up (88.125 -> 88.13).
    assert fmt_percent(k / 320) == text
