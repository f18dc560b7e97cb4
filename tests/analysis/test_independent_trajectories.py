"""Robot evidence is counted by independent trajectory, and raised budgets are reported.

Hand-made records: three YOTO runs matched to participants 01-03, two trials
each. The sidecar of each run names its trials' trajectories (as
``robot.runs.trial.RunRecords`` writes them); run 02 copies run 01's trajectories.
"""

from __future__ import annotations

import math

from analysis.accuracy import accuracy
from analysis.load import load_records
from protocols import TRIALS, robot_path, write_table


def robot_run(root, participant, correct, trajectories, raised=()):
    label = f"yotom{participant}s0"
    rows = [dict(agent=label, agent_kind="robot", strategy="yoto", matched_to=participant,
                 session=label, trial=t, design_trial=t, reference="A",
                 comparison_1="A", comparison_2="B", comparison_3="C", comparison_4="D",
                 match_position=1, response=1 if c else 2, correct=c, n_touches=5,
                 response_time=7.5) for t, c in zip((1, 2), correct, strict=True)]
    write_table(robot_path(root, label, "beh"), rows, TRIALS,
                {"strategy": "yoto", "configuration": "c", "matched_to": participant,
                 "trajectories": {"1": trajectories[0], "2": trajectories[1]},
                 "raised_budgets": list(raised)})


def test_copied_trajectories_count_once_and_raised_budgets_are_noted(tmp_path):
    robot_run(tmp_path, "01", (1, 1), ("t1", "t2"), raised=(2,))
    robot_run(tmp_path, "02", (1, 1), ("t1", "t2"))          # a replay of 01: one sample
    robot_run(tmp_path, "03", (0, 1), ("t5", "t6"))
    records = load_records(tmp_path)
    table = accuracy(records.trials).set_index("group").loc["yoto"]
    # by hand: independent units 01 (2/2) and 03 (1/2); 4 trials, 3 correct
    assert (table["n_units"], table["n_trials"], table["n_correct"]) == (2, 4, 3)
    assert table["mean"] == 0.75
    assert math.isclose(table["sd"], math.sqrt(0.125))  # SD of (1.0, 0.5), ddof 1
    notes = " ".join(records.notes)
    assert "2 robot trial(s) replay a trajectory already counted" in notes
    assert "1 participant trial(s) had fewer than 5 touches" in notes


def test_distinct_trajectories_all_count(tmp_path):
    for k, participant in enumerate(("01", "02", "03")):
        robot_run(tmp_path, participant, (1, 0), (f"a{k}", f"b{k}"))
    table = accuracy(load_records(tmp_path).trials).set_index("group").loc["yoto"]
    assert (table["n_units"], table["n_trials"]) == (3, 6)
