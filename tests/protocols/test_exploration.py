"""The exploration model's next-visit rule: its probabilities by hand, its draws following
them, the simulator's records unchanged by drawing through it, and the fit file's reader."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from protocols import RecordError, TartError, write_table
from protocols.exploration import (
    EXPLORATION,
    PARAMETERS,
    draw_next_visit,
    explorer,
    next_visit_probabilities,
    proposal_table,
    read_explorers,
    transition_table,
    visit_proposal,
)


def test_the_proposal_by_hand():
    # r = 0.2 to the reference; of the rest (0.8) s = 0.5 to the chosen 2 (0.4); the other
    # 0.4 over comparisons 1, 3, 4 in the ratio 1 : 3 : 0
    assert visit_proposal(0.2, 0.5, [1, 0, 3, 0], chosen=2) == pytest.approx(
        [0.2, 0.1, 0.4, 0.3, 0.0])
    table = proposal_table(0.2, 0.5, [1, 0, 3, 0])
    assert table.shape == (4, 5)
    assert table.sum(axis=1) == pytest.approx(np.ones(4))
    # chosen 1: the other comparisons are 2, 3, 4 with weights 0, 3, 0: all to 3
    assert table[0] == pytest.approx([0.2, 0.4, 0.0, 0.4, 0.0])
    # chosen 4 leaves 1, 2, 3 with weights 1, 0, 3
    assert table[3] == pytest.approx([0.2, 0.1, 0.0, 0.3, 0.4])


def test_the_others_share_alike_when_their_weights_are_all_zero():
    assert visit_proposal(0.1, 0.6, [0, 1, 0, 0], chosen=2) == pytest.approx(
        [0.1, 0.12, 0.54, 0.12, 0.12])


def test_never_the_object_touched_last():
    q = np.array([0.2, 0.1, 0.4, 0.3, 0.0])
    table = transition_table(q)
    assert np.diag(table) == pytest.approx(np.zeros(5))
    assert table.sum(axis=1) == pytest.approx(np.ones(5))
    # after comparison 2 (q = 0.4): the rest renormalised over 0.6
    assert table[2] == pytest.approx([0.2 / 0.6, 0.1 / 0.6, 0.0, 0.3 / 0.6, 0.0])
    # a proposal that can only repeat the last object: the others alike (never a hang)
    assert transition_table(np.array([1.0, 0, 0, 0, 0]))[0] == pytest.approx(
        [0, 0.25, 0.25, 0.25, 0.25])


@pytest.mark.parametrize(("r", "s", "w", "chosen", "last"), [
    (0.2, 0.82, [0.4, 0.1, 0.3, 0.2], 3, 4),
    (0.2, 0.82, [0.4, 0.1, 0.3, 0.2], 3, 3),
    (0.45, 0.3, [0.1, 0.6, 0.2, 0.1], 1, 0),
    (0.05, 0.95, [0.25, 0.25, 0.25, 0.25], 4, 2),
])
def test_the_draws_follow_the_probabilities(r, s, w, chosen, last):
    rng = np.random.default_rng(11)
    n = 6000
    draws = np.array([draw_next_visit(rng, r, s, w, chosen, last) for _ in range(n)])
    assert last not in draws
    p = next_visit_probabilities(r, s, w, chosen, last)
    counts = np.bincount(draws, minlength=5)
    se = np.sqrt(n * p * (1 - p))
    assert np.all(np.abs(counts - n * p) <= 4.5 * se + 1e-9)


def test_a_degenerate_rule_draws_without_hanging():
    rng = np.random.default_rng(0)
    draws = {draw_next_visit(rng, 1.0, 0.5, [0.25] * 4, 2, 0) for _ in range(200)}
    assert draws == {1, 2, 3, 4}


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="chosen"):
        visit_proposal(0.2, 0.5, [0.25] * 4, chosen=0)
    with pytest.raises(ValueError, match="last"):
        next_visit_probabilities(0.2, 0.5, [0.25] * 4, chosen=1, last=5)
    with pytest.raises(ValueError, match="4 weights"):
        proposal_table(0.2, 0.5, [0.5, 0.5])


# The simulator's visits of participant 0, seed 3, on a 5-fabric design, as the code drew
# them before the rule moved here (commit f4a29ff~1): the same random numbers, the same visits.
BEFORE = {
    "paper": "0123414 012342 0123434 0123404 012341 012342 01234 0123402 012341 01234 012340 "
             "012341 012341 01234 01234 01234 01234 012342 0123430 012340",
    "revisits": "0123401 012343 0123403 0123412 012340 0123403 012343 0123403 01234 0123404 "
                "012340 012341 012343 01234 01234 01234 01234 012342 0123404 0123414",
}


@pytest.mark.parametrize(("case", "model"), [
    ("paper", {}), ("revisits", {"revisit_reference": 0.4, "revisit_chosen": 0.3})])
def test_the_simulator_draws_the_same_visits_as_before(case, model):
    from study.design import canonical_design
    from study.simulate import SimulationModel, simulate_participant

    design = canonical_design(["A", "B", "C", "D", "E"], seed=1).assign(trial=range(1, 21))
    _, touches, _ = simulate_participant(design, "sim01", 0, seed=3,
                                         model=SimulationModel(**model))
    visits = " ".join("".join(str(o) for o in g["object"])
                      for _, g in touches.groupby("trial", sort=True))
    assert visits == BEFORE[case]


def _fit_rows(agent="01", **values):
    base = {"revisit_reference": 0.2, "revisit_chosen": 0.8, "preference_1": 0.1,
            "preference_2": 0.2, "preference_3": 0.3, "preference_4": 0.4}
    base.update(values)
    return [{"agent": agent, "agent_kind": "human", "parameter": p, "estimate": base.get(p),
             "ci_low": None, "ci_high": None, "identified": 1, "n_trials": 32, "n_events": 60}
            for p in PARAMETERS]


def test_the_fit_file_gives_each_participants_rule(tmp_path):
    path = tmp_path / "fit_exploration.tsv"
    write_table(path, _fit_rows("01") + _fit_rows("02", revisit_reference=0.5)
                + _fit_rows("03", revisit_chosen=None), EXPLORATION)
    found = read_explorers(path)
    assert sorted(found) == ["01", "02"]  # 03's revisits were not estimable
    assert found["02"].revisit_reference == 0.5
    assert found["01"].preference == (0.1, 0.2, 0.3, 0.4)
    assert found["01"].probabilities(chosen=4, last=0) == pytest.approx(
        next_visit_probabilities(0.2, 0.8, [0.1, 0.2, 0.3, 0.4], 4, 0))
    with pytest.raises(TartError, match=r"no fitted next-visit parameters for participant "
                                         r"'09' \(participants: 01, 02\)"):
        explorer(path, "09")


def test_a_bad_fit_file_is_a_located_error(tmp_path):
    path = tmp_path / "fit_exploration.tsv"
    write_table(path, _fit_rows(revisit_reference=1.5), EXPLORATION)
    with pytest.raises(RecordError, match="participant 01: a probability outside"):
        read_explorers(path)
    text = path.read_text(encoding="utf-8").replace("revisit_chosen", "revisit_everything")
    path.write_text(text, encoding="utf-8")
    with pytest.raises(RecordError, match=r"row \d+: column 'parameter'"):
        read_explorers(path)
    frame = pd.DataFrame(_fit_rows())
    assert list(frame.columns) == EXPLORATION.column_names
