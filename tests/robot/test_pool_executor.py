"""Trials run side by side in local processes give the records of a sequential run."""

from __future__ import annotations

import pandas as pd
import pytest

from robot.execution.driver import run_protocol
from tests.robot.test_run_protocol import TINY_SET, replay_dataset


def tables(root):
    """Every TSV under ``root``, less the decision-latency column no two runs share."""
    out = {}
    for path in sorted((root / "derivatives" / "tart-robot").rglob("*.tsv")):
        frame = pd.read_csv(path, sep="\t", dtype=str, keep_default_na=False)
        out[path.relative_to(root).as_posix()] = frame.drop(columns=["compute_s"],
                                                            errors="ignore")
    return out


@pytest.mark.slow
def test_two_worker_processes_write_the_records_of_one(tmp_path):
    replay_dataset(tmp_path / "ds")
    path = tmp_path / "run.yaml"
    path.write_text("kind: robot-run\nname: pool\nlayouts: {random: {trials: 3}}\n"
                    "strategies: [variance, yoto]\nbudgets: [6, 7]\n"
                    "sensor: {kind: replay, path: ds}\n")
    alone = run_protocol(path, tmp_path / "one", overrides=TINY_SET, progress=False)
    pooled = run_protocol(path, tmp_path / "two", overrides=TINY_SET, progress=False,
                          workers=2)
    assert (alone.trials_run, pooled.trials_run) == (6, 6)  # 3 trials x (variance, yoto)
    one, two = tables(tmp_path / "one"), tables(tmp_path / "two")
    assert sorted(one) == sorted(two) and len(one) == 9  # 3 runs x beh, events, rounds
    for name in one:
        pd.testing.assert_frame_equal(one[name], two[name], obj=name)
    again = run_protocol(path, tmp_path / "two", overrides=TINY_SET, progress=False, workers=2)
    assert (again.trials_run, again.trials_skipped) == (0, 6)
