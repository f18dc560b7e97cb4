"""``tart demo`` designs, runs the robot strategies and finishes with a path."""

from __future__ import annotations

import pytest

pytest.importorskip("taxim")

from protocols import TRIALS, read_table
from tart.cli import main

pytestmark = [pytest.mark.slow, pytest.mark.sim]


def test_demo_on_one_trial_writes_every_strategy(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("TART_CACHE_DIR", str(tmp_path / "cache"))
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--trials", "1", "--no-progress"]) == 0
    runs = sorted(p.name for p in (out / "data" / "robot").iterdir())
    # YOTO at 5 touches, the four touching strategies at budgets 7 and 9
    assert runs == sorted(["yoto05s7"] + [f"{s}{b:02d}s7" for s in
                                          ("variance", "entropy", "random", "toptwo")
                                          for b in (7, 9)])
    table = read_table(out / "data" / "robot" / "variance09s7" /
                       "run-variance09s7_task-fabric4afc_beh.tsv", TRIALS)
    assert table["n_touches"].tolist() == [9]
    text = capsys.readouterr().out
    assert "demo done" in text
    # a rerun skips the finished trial
    assert main(["demo", "--out", str(out), "--trials", "1", "--no-progress"]) == 0
    assert "0 trial(s) run, 5 already done" in capsys.readouterr().out
