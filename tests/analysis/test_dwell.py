"""Dwell distributions and Jensen–Shannon matrices on hand-made trials."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from analysis.dwell import (
    DWELL_COLUMNS,
    dwell_distributions,
    js_inter_participant,
    js_matrix,
    js_participant_strategy,
    js_strategy_strategy,
)

from .conftest import frame, trial

P = [0.1, 0.2, 0.3, 0.4, 0.0]
Q = [0.3, 0.3, 0.2, 0.1, 0.1]
JS_PQ = 0.4144720185  # scipy's test_jensenshannon reference value (base 2)
JS_ONEHOT_UNIFORM = 0.7810163551  # [1,0,0,0,0] vs uniform over 5, same source


def touches_for(agent: str, trial_no: int, shares: list[float], session: str = "01",
                scale: float = 10.0) -> list[dict]:
    """Touch records whose durations per object are ``scale * shares``; split in two visits."""
    rows, onset = [], 0.0
    for obj, share in enumerate(shares):
        if share == 0:
            continue
        for half in (0.5, 0.5):
            rows.append({"agent": agent, "session": session, "trial": trial_no,
                         "onset": onset, "duration": scale * share * half, "object": obj,
                         "source": "video"})
            onset += scale * share * half
    return rows


def test_dwell_sums_durations_per_object_and_normalises():
    trials = frame([trial("a", 1, 1), trial("a", 2, 1)])
    touches = pd.DataFrame(touches_for("a", 1, P))
    d = dwell_distributions(trials, touches)
    np.testing.assert_allclose(d.loc[0, DWELL_COLUMNS].to_numpy(float), P, atol=1e-12)
    assert d.loc[0, "dwell_total"] == pytest.approx(10.0)
    assert d.loc[1, DWELL_COLUMNS].isna().all()  # trial 2 has no touches


def test_inter_participant_is_averaged_over_shared_design_trials():
    # a and b share design trials 1 and 2 (met in different orders); c shares only 2.
    trials = frame([trial("a", 1, 1, trial=1), trial("a", 2, 1, trial=2),
                    trial("b", 2, 1, trial=1), trial("b", 1, 1, trial=2),
                    trial("c", 2, 1, trial=1)])
    touches = pd.DataFrame(
        touches_for("a", 1, P) + touches_for("a", 2, [1, 0, 0, 0, 0])
        + touches_for("b", 2, Q) + touches_for("b", 1, [0.2] * 5)
        + touches_for("c", 1, [1, 0, 0, 0, 0]))
    long = js_inter_participant(dwell_distributions(trials, touches))
    m = js_matrix(long, rows=["a", "b", "c"], cols=["a", "b", "c"])
    # a-b: trial 1 is P vs Q, trial 2 is one-hot vs uniform -> mean of the two references
    assert m.loc["a", "b"] == pytest.approx((JS_PQ + JS_ONEHOT_UNIFORM) / 2, abs=1e-9)
    assert m.loc["b", "a"] == pytest.approx(m.loc["a", "b"], abs=1e-15)
    assert m.loc["a", "c"] == pytest.approx(0.0, abs=1e-12)  # identical one-hot
    assert m.loc["b", "c"] == pytest.approx(JS_ONEHOT_UNIFORM, abs=1e-9)
    assert np.isnan(m.loc["a", "a"])  # a trial is never paired with itself
    n = long.set_index(["row", "col"])["n_pairs"]
    assert (n[("a", "b")], n[("a", "c")]) == (2, 1)


def test_participant_strategy_pairs_matched_trials_only_with_their_participant():
    trials = frame([
        trial("01", 1, 1), trial("02", 1, 1),
        trial("var", 1, 1, kind="robot", strategy="variance", matched_to="01", trial=1,
              session="r"),
        trial("var", 1, 1, kind="robot", strategy="variance", matched_to="02", trial=2,
              session="r"),
    ])
    touches = pd.DataFrame(touches_for("01", 1, P) + touches_for("02", 1, [0.2] * 5)
                           + touches_for("var", 1, Q, session="r")
                           + touches_for("var", 2, [1, 0, 0, 0, 0], session="r"))
    long = js_participant_strategy(dwell_distributions(trials, touches)).set_index(
        ["row", "col"])
    assert long.loc[("01", "variance"), "mean"] == pytest.approx(JS_PQ, abs=1e-9)
    assert long.loc[("02", "variance"), "mean"] == pytest.approx(JS_ONEHOT_UNIFORM, abs=1e-9)
    assert (long["n_pairs"] == 1).all()


def test_strategy_strategy_uses_same_participant_and_design_trial():
    rows, touches = [], []
    for s, agent, shares in (("variance", "v", P), ("entropy", "e", Q)):
        rows.append(trial(agent, 1, 1, kind="robot", strategy=s, matched_to="01", trial=1,
                          session="r"))
        rows.append(trial(agent, 1, 1, kind="robot", strategy=s, matched_to="02", trial=2,
                          session="r"))
        touches += touches_for(agent, 1, shares, session="r")
        touches += touches_for(agent, 2, [0.2] * 5, session="r")
    long = js_strategy_strategy(dwell_distributions(frame(rows), pd.DataFrame(touches)))
    m = js_matrix(long, rows=["variance", "entropy"], cols=["variance", "entropy"])
    # trial matched to 01: P vs Q; to 02: identical uniform (0) -> mean JS_PQ / 2
    assert m.loc["variance", "entropy"] == pytest.approx(JS_PQ / 2, abs=1e-9)
    assert np.isnan(m.loc["variance", "variance"])
