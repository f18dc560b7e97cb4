"""The participant-level tests against R's and hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import t as t_dist
from scipy.stats import ttest_1samp

from analysis.stats import (
    clustered_mcnemar,
    durkalski_test,
    friedman_strategies,
    mcnemar_test,
    mixed_vs_participants,
    paired_participants,
)

from .conftest import frame, trial


def test_mcnemar_reference_table():
    # R: mcnemar.test(matrix(c(20, 8, 40, 12), 2)) -> X2 = 20.021, p = 7.66e-06;
    # exact (binom.test(40, 48)) p = 3.305e-06.
    r = mcnemar_test([[20, 40], [8, 12]])
    assert r["chi2"] == pytest.approx(20.0208, abs=1e-4)
    assert r["p_chi2"] == pytest.approx(7.66e-06, rel=1e-3)
    assert r["p_exact"] == pytest.approx(3.305e-06, rel=1e-3)


def _study(robot_right: dict[str, list[int]], human_right: dict[str, list[int]]) -> list[dict]:
    rows = []
    for i, (p, outcomes) in enumerate(human_right.items()):
        for d, (h, r) in enumerate(zip(outcomes, robot_right[p], strict=True), start=1):
            rows.append(trial(p, d, h))
            rows.append(trial("var", d, r, kind="robot", strategy="variance", matched_to=p,
                              trial=100 * i + d, session="r"))
    return rows


def test_durkalski_statistic_is_rs_and_the_t_identity():
    # six participants of 16 pairs, d_k = (b_k - c_k) / 16 = (4, 8, -2, 6, 1, 5) / 16;
    # R: d <- c(.25, .5, -.125, .375, .0625, .3125); sum(d)^2 / sum(d^2) = 3.31506849315068,
    # pchisq(., 1, lower.tail = FALSE) = 0.0686474601424763
    b = [4, 8, 0, 6, 1, 5]
    c = [0, 0, 2, 0, 0, 0]
    human, robot, cluster = [], [], []
    for k, (bk, ck) in enumerate(zip(b, c, strict=True)):
        pairs = [(1, 0)] * bk + [(0, 1)] * ck + [(1, 1)] * (16 - bk - ck)
        human += [h for h, _ in pairs]
        robot += [r for _, r in pairs]
        cluster += [k] * 16
    out = durkalski_test(np.array(human), np.array(robot), np.array(cluster))
    assert out["n_clusters"] == 6
    assert out["chi2"] == pytest.approx(3.31506849315068, rel=1e-12)
    assert out["p_val"] == pytest.approx(0.0686474601424763, rel=1e-12)
    # X² = K t² / (K - 1 + t²), t the one-sample t of the d_k (scipy)
    t = ttest_1samp(np.array(b) / 16 - np.array(c) / 16, 0).statistic
    assert out["chi2"] == pytest.approx(6 * t ** 2 / (5 + t ** 2), rel=1e-12)


def test_clustered_mcnemar_pairs_matched_trials_per_participant():
    # participant 01: 3 human-only, 1 robot-only of 4 pairs (d = 2/4); 02: 0 and 2 (d = -2/4);
    # 03: 1 and 0 (d = 1/4). X² = (1/4)² / (1/4 + 1/4 + 1/16) = 1/9
    human = {"01": [1, 1, 1, 0], "02": [0, 0, 1, 1], "03": [1, 1, 1, 1]}
    robot = {"01": [0, 0, 0, 1], "02": [1, 1, 1, 1], "03": [0, 1, 1, 1]}
    out = clustered_mcnemar(frame(_study(robot, human))).iloc[0]
    assert (out["n_units"], out["n_pairs"]) == (3, 12)
    assert (out["both_correct"], out["human_only"], out["robot_only"], out["both_wrong"]) == \
        (5, 4, 3, 0)
    assert out["chi2"] == pytest.approx(1 / 9)
    assert out["p_val"] == pytest.approx(math.erfc(math.sqrt(1 / 9) / math.sqrt(2)))


def test_friedman_across_strategies_is_rs():
    # per-participant accuracies over two design trials (rows 01-04; V, E, R):
    # (1, .5, 0), (.5, .5, 0), (1, 0, .5), (1, 1, .5). R: friedman.test(matrix(c(1, .5, 0,
    # .5, .5, 0, 1, 0, .5, 1, 1, .5), byrow = TRUE, ncol = 3)): 5.14285714285714,
    # p = 0.0764262869907681 (ties corrected)
    table = {"01": ((1, 1), (1, 0), (0, 0)), "02": ((1, 0), (1, 0), (0, 0)),
             "03": ((1, 1), (0, 0), (1, 0)), "04": ((1, 1), (1, 1), (1, 0))}
    rows = []
    for s_index, strategy in enumerate(("variance", "entropy", "random")):
        for p, outcomes in table.items():
            for d, correct in enumerate(outcomes[s_index], start=1):
                rows.append(trial(strategy, d, correct, kind="robot", strategy=strategy,
                                  matched_to=p, trial=10 * int(p) + d, session="r"))
    out = friedman_strategies(frame(rows)).iloc[0]
    assert out["Q"] == pytest.approx(5.14285714285714, rel=1e-12)
    assert out["p_val"] == pytest.approx(0.0764262869907681, rel=1e-12)
    assert (out["dof"], out["n_units"], out["n_trials"], out["n_strategies"]) == (2, 4, 8, 3)


def test_mixed_model_row_per_strategy_with_participants_as_units():
    rng = np.random.default_rng(5)
    human = {f"{p:02d}": list((rng.random(16) < 0.55).astype(int)) for p in range(1, 9)}
    robot = {p: list((rng.random(16) < 0.95).astype(int)) for p in human}
    out = mixed_vs_participants(frame(_study(robot, human)))
    assert len(out) == 1
    row = out.iloc[0]
    assert (row["versus"], row["group"], row["n_units"], row["dof"]) == ("humans", "variance",
                                                                       8, 7)
    assert row["difference"] > 0.2 and row["p_val"] < 0.01
    assert row["ci_low"] < row["difference"] < row["ci_high"]
    # one participant: no interval (t with 0 df), so no row
    one = {"01": human["01"]}
    assert mixed_vs_participants(frame(_study({"01": robot["01"]}, one))).empty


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


def test_a_further_grouping_is_one_argument():
    # a column of the participants' trials (here a site) joins the layouts as a crossed
    # random intercept; on a site that explains nothing the estimate is the same
    rng = np.random.default_rng(9)
    human = {f"{p:02d}": list((rng.random(8) < 0.6).astype(int)) for p in range(1, 7)}
    robot = {p: list((rng.random(8) < 0.9).astype(int)) for p in human}
    trials = frame(_study(robot, human))
    trials["site"] = np.where(trials["participant"].astype(str) < "04", "A", "B")
    plain = mixed_vs_participants(trials).iloc[0]
    sited = mixed_vs_participants(trials, shared=("design_trial", "site")).iloc[0]
    assert len(sited["sd_shared"].split(";")) == 2
    assert sited["difference"] == pytest.approx(plain["difference"], abs=0.02)
