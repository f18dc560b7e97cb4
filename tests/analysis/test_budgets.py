"""Runs of one strategy at several budgets are reported apart, not pooled."""

from __future__ import annotations

from analysis.load import load_records
from protocols import TRIALS, TrialRecord, robot_path, write_table


def robot_trial(agent, trial, correct, n_touches):
    return TrialRecord(agent=agent, agent_kind="robot", strategy="variance", matched_to=None,
                       session=agent, trial=trial, design_trial=trial, reference="A",
                       comparison_1="A", comparison_2="B", comparison_3="C", comparison_4="D",
                       match_position=1, response=1 if correct else 2, correct=int(correct),
                       n_touches=n_touches, response_time=1.0)


def test_budgets_of_one_strategy_become_separate_groups(tmp_path):
    # budget 7: 1 of 2 correct; budget 9: 2 of 2 correct (by construction)
    for agent, budget, outcomes in (("v7", 7, [1, 0]), ("v9", 9, [1, 1])):
        rows = [robot_trial(agent, i + 1, c, budget) for i, c in enumerate(outcomes)]
        write_table(robot_path(tmp_path, agent, "beh"), rows, TRIALS,
                    {"configuration": "demo", "budget": budget})
    trials = load_records(tmp_path).trials
    accuracy = trials.groupby("group")["correct"].mean().to_dict()
    assert accuracy == {"variance@7": 0.5, "variance@9": 1.0}


def test_single_budget_keeps_the_plain_strategy(tmp_path):
    rows = [robot_trial("v9", 1, 1, 9)]
    write_table(robot_path(tmp_path, "v9", "beh"), rows, TRIALS, {"budget": 9})
    assert load_records(tmp_path).trials["group"].tolist() == ["variance"]
