"""`check_design` finds each kind of violation in hand-made designs."""

from __future__ import annotations

import itertools

import pandas as pd

from study.design import OrderConstraints, canonical_design, participant_order
from study.design_check import check_design


def sound_order():
    canonical = canonical_design(["A", "B", "C", "D", "E"], 4, 3)
    return participant_order(canonical, 0, "01", seed=3)


def rules(violations):
    return sorted({v.rule for v in violations})


def test_sound_design_passes():
    assert check_design(sound_order()) == []


def test_reference_as_distractor_and_duplicate_distractor():
    d = sound_order()
    row = d.iloc[0]
    other = [c for c in ("comparison_1", "comparison_2", "comparison_3", "comparison_4")
             if c != f"comparison_{row['match_position']}"]
    d.loc[0, other[0]] = d.loc[0, other[1]]
    found = check_design(d)
    assert "distractor-twice" in rules(found)
    assert any(v.trial == 1 for v in found if v.rule == "distractor-twice")


def test_consecutive_reference_is_reported_with_its_trial():
    d = sound_order()
    swapped = d.copy()
    # put trial 2's layout right after an equal reference: duplicate trial 1 layout into row 2
    swapped.iloc[1, 2:] = d.iloc[0, 2:]
    found = [v for v in check_design(swapped) if v.rule == "repeat-reference"]
    assert [v.trial for v in found] == [2]


def test_match_position_run_limit():
    d = sound_order()
    runs = check_design(d, OrderConstraints(max_match_position_run=1))
    assert all(v.rule == "match-position-run" for v in runs)
    # one violation per run of two or more equal match positions
    manual = sum(1 for _, g in itertools.groupby(d["match_position"]) if len(list(g)) > 1)
    assert len(runs) == manual


def test_unbalanced_design_is_reported():
    d = sound_order()
    d = d[d["trial"] != d["trial"].max()].copy()  # drop the last trial
    found = rules(check_design(d))
    assert "reference-counts" in found
    assert "match-positions" in found
    assert "distractor-balance" in found


def test_participants_must_share_layouts():
    a = sound_order()
    b = a.copy()
    b["participant"] = "02"
    b.loc[0, "comparison_1"], b.loc[0, "comparison_2"] = a.loc[0, "comparison_2"], a.loc[
        0, "comparison_1"]
    both = pd.concat([a, b], ignore_index=True)
    assert "design-trial-layout" in rules(check_design(both))
