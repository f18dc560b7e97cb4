"""McNemar, Cochran's Q and the paired per-participant tests against published / hand values."""

from __future__ import annotations

import math

import pytest
from scipy.stats import t as t_dist

from analysis.stats import cochran_strategies, mcnemar_test, mcnemar_vs_humans, paired_participants

from .conftest import frame, trial


def test_mcnemar_reference_table():
    # R: mcnemar.test(matrix(c(20, 8, 40, 12), 2)) -> X2 = 20.021, p = 7.66e-06;
    # exact (binom.test(40, 48)) p = 3.305e-06.
    r = mcnemar_test([[20, 40], [8, 12]])
    assert r["chi2"] == pytest.approx(20.0208, abs=1e-4)
    assert r["p_chi2"] == pytest.approx(7.66e-06, rel=1e-3)
    assert r["p_exact"] == pytest.approx(3.305e-06, rel=1e-3)


def test_mcnemar_vs_humans_pairs_matched_trials():
    # Build the same table from trials: 20 both right, 40 human only, 8 robot only, 12 neither.
    cells = [(1, 1)] * 20 + [(1, 0)] * 40 + [(0, 1)] * 8 + [(0, 0)] * 12
    rows = []
    for d, (h, r) in enumerate(cells, start=1):
        rows.append(trial("01", d, h))
        rows.append(trial("var", d, r, kind="robot", strategy="variance", matched_to="01",
                          session="r"))
    out = mcnemar_vs_humans(frame(rows)).iloc[0]
    assert (out["both_correct"], out["human_only"], out["robot_only"], out["both_wrong"]) == \
        (20, 40, 8, 12)
    assert out["p_exact"] == pytest.approx(3.305e-06, rel=1e-3)


def test_cochran_q_hand_computed():
    # Q = (k-1)[k*sum(C^2) - N^2] / [k*N - sum(R^2)] with columns (3, 3, 1), rows (2, 1, 3, 1):
    # 2 * (3*19 - 49) / (21 - 15) = 8/3; p = chi2.sf(8/3, 2) = exp(-4/3).
    table = {"01": (1, 1, 0), "02": (1, 0, 0), "03": (1, 1, 1), "04": (0, 1, 0)}
    rows = []
    for s_index, strategy in enumerate(("variance", "entropy", "random")):
        for p, outcome in table.items():
            rows.append(trial(strategy, 1, outcome[s_index], kind="robot", strategy=strategy,
                              matched_to=p, trial=int(p), session="r"))
    out = cochran_strategies(frame(rows)).iloc[0]
    assert out["Q"] == pytest.approx(8 / 3)
    assert out["dof"] == 2 and out["n_trials"] == 4
    assert out["p_val"] == pytest.approx(math.exp(-4 / 3))


def test_paired_t_and_wilcoxon_hand_computed():
    # Humans all wrong; the robot gets 1..4 of 4 right for participants 01..04.
    # Differences d = (.25, .5, .75, 1): t = mean/(sd/sqrt(4)) = 0.625/(0.3227486/2) = 3.8729833,
    # dof 3; Wilcoxon: all 4 differences positive and distinct -> W = 0, exact two-sided
    # p = 2 / 2^4 = 0.125.
    rows = []
    for i, p in enumerate(("01", "02", "03", "04"), start=1):
        for d in range(1, 5):
            rows.append(trial(p, d, 0))
            rows.append(trial("var", d, int(d <= i), kind="robot", strategy="variance",
                              matched_to=p, trial=10 * i + d, session="r"))
    out = paired_participants(frame(rows)).iloc[0]
    assert out["n"] == 4
    assert out["mean_robot"] == pytest.approx(0.625)
    assert abs(out["T"]) == pytest.approx(3.872983346207417, rel=1e-9)
    assert out["dof"] == 3
    assert out["p_t"] == pytest.approx(2 * t_dist.sf(3.872983346207417, 3), rel=1e-9)
    assert out["W"] == 0.0
    assert out["p_w"] == pytest.approx(0.125)


def test_wilcoxon_with_ties_uses_the_normal_approximation_like_r():
    # Robot gets (1, 1, 2, 2, 3, 0) of 4 right, humans none: d = (.25, .25, .5, .5, .75, 0).
    # By hand, as R's wilcox.test(paired = TRUE, correct = TRUE): the zero is dropped, n = 5,
    # ranks (1.5, 1.5, 3.5, 3.5, 5), V = 15; var = 5*6*11/24 - (6 + 6)/48 = 13.5;
    # z = (15 - 7.5 - 0.5) / sqrt(13.5); p = 2 * (1 - Phi(z)) = 0.05676.
    rows = []
    for i, (p, k) in enumerate(zip(("01", "02", "03", "04", "05", "06"), (1, 1, 2, 2, 3, 0),
                                   strict=True)):
        for d in range(1, 5):
            rows.append(trial(p, d, 0))
            rows.append(trial("var", d, int(d <= k), kind="robot", strategy="variance",
                              matched_to=p, trial=10 * i + d, session="r"))
    out = paired_participants(frame(rows)).iloc[0]
    z = 7 / math.sqrt(13.5)
    assert out["p_w"] == pytest.approx(math.erfc(z / math.sqrt(2)), rel=1e-9)
    assert out["p_w"] == pytest.approx(0.05676, abs=5e-6)
