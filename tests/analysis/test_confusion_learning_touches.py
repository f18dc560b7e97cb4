"""Confusion matrices, per-fabric accuracy, learning curves and touch counts, by hand."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from analysis.accuracy import confusion_matrix, fabric_accuracy
from analysis.learning import learning_curves
from analysis.touches import touches_distribution, touches_per_trial

from .conftest import frame, trial

AB = {"reference": "A", "comparison_1": "A", "comparison_2": "B", "comparison_3": "C",
      "comparison_4": "D", "match_position": 1}
BA = {"reference": "B", "comparison_1": "C", "comparison_2": "B", "comparison_3": "A",
      "comparison_4": "D", "match_position": 2}


def test_confusion_rows_reference_columns_chosen_fabric():
    t = frame([trial("a", 1, 1, **AB), trial("a", 2, 0, response=3, **AB),
               trial("a", 3, 0, response=3, **BA), trial("a", 4, 1, **BA),
               trial("a", 5, 0, response=None, **BA)])
    t.loc[4, "response"] = pd.NA  # unanswered: left out
    m = confusion_matrix(t, ["A", "B", "C", "D"])
    expected = pd.DataFrame([[1, 0, 1, 0], [1, 1, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]],
                            index=list("ABCD"), columns=list("ABCD"))
    pd.testing.assert_frame_equal(m, expected, check_dtype=False)
    norm = confusion_matrix(t, ["A", "B", "C", "D"], normalize=True)
    assert norm.loc["A", "A"] == 0.5 and np.isnan(norm.loc["C", "C"])
    fab = fabric_accuracy(t)
    assert fab.loc["A", "humans"] == pytest.approx(0.5)
    assert fab.loc["B", "humans"] == pytest.approx(1 / 3)


def rounds_rows(agent: str, trial_no: int, correct: list[int], var: list[float],
                entropy: list[float]) -> list[dict]:
    return [{"agent": agent, "trial": trial_no, "round": r, "n_touches": 5 + r,
             "touched": None if r == 0 else 1, "prediction": 1,
             "p_1": 0.7, "p_2": 0.1, "p_3": 0.1, "p_4": 0.1,
             "var_1": v, "var_2": v, "var_3": v, "var_4": v, "entropy": h, "correct": c}
            for r, (c, v, h) in enumerate(zip(correct, var, entropy, strict=True))]


def test_learning_curves_mean_and_sd_across_runs():
    t = frame([trial("r1", 1, 1, kind="robot", strategy="variance", session="r1"),
               trial("r1", 2, 1, kind="robot", strategy="variance", session="r1"),
               trial("r2", 1, 1, kind="robot", strategy="variance", session="r2")])
    r = pd.DataFrame(rounds_rows("r1", 1, [0, 1], [0.4, 0.2], [1.2, 0.8])
                     + rounds_rows("r1", 2, [0, 0], [0.2, 0.2], [1.0, 0.6])
                     + rounds_rows("r2", 1, [1, 1], [0.1, 0.1], [0.5, 0.4]))
    c = learning_curves(r, t).set_index("round")
    # round 0: run r1 accuracy 0, r2 accuracy 1 -> mean 0.5, SD 0.7071; variance r1 0.3, r2 0.1
    assert c.loc[0, "accuracy_mean"] == pytest.approx(0.5)
    assert c.loc[0, "accuracy_sd"] == pytest.approx(np.sqrt(0.5))
    assert c.loc[0, "variance_mean"] == pytest.approx(0.2)
    assert c.loc[0, "entropy_mean"] == pytest.approx((1.1 + 0.5) / 2)
    # round 1: r1 accuracy 0.5, r2 1 -> 0.75
    assert c.loc[1, "accuracy_mean"] == pytest.approx(0.75)
    assert (c["n_units"] == 2).all() and c.loc[1, "n_trials"] == 3


def test_touches_per_design_trial_mean_and_standard_error():
    t = frame([trial("a", 1, 1, n_touches=5), trial("b", 1, 1, n_touches=7),
               trial("c", 1, 1, n_touches=9), trial("a", 2, 1, n_touches=6),
               trial("b", 2, 1, n_touches=6)])
    r = touches_per_trial(t).set_index("design_trial")
    # by hand: (5, 7, 9): mean 7, SD 2, SE 2/sqrt(3); (6, 6): SE 0
    assert r.loc[1, "mean"] == 7.0 and r.loc[1, "se"] == pytest.approx(2 / np.sqrt(3))
    assert r.loc[2, "se"] == 0.0 and r.loc[2, "n_participants"] == 2
    dist = touches_distribution(t).set_index("group")
    assert dist.loc["humans", 6] == 2 and dist.loc["humans", 9] == 1
