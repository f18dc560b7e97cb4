"""``tart demo``: design, simulated participants, matched robot runs, and a report with both."""

from __future__ import annotations

import pytest

pytest.importorskip("taxim")

from protocols import TRIALS, read_table
from tart import pipeline
from tart.cli import main

pytestmark = [pytest.mark.slow, pytest.mark.sim]


def test_demo_compares_simulated_participants_with_matched_robots(tmp_path, monkeypatch,
                                                                   capsys):
    from robot.survey import difficulty

    monkeypatch.setenv("TART_CACHE_DIR", str(tmp_path / "cache"))
    # step 2's similarity from 3 touches of each fabric, not 12 (its 96 renders were most of
    # this test's time; the measure is tests/robot/test_catalogue_difficulty.py's)
    measure = difficulty.measure_difficulty
    monkeypatch.setattr(difficulty, "measure_difficulty",
                        lambda sensor, fabrics, **kw: measure(sensor, fabrics,
                                                              **{**kw, "touches": 3}))
    out = tmp_path / "demo"
    # the robot trials in this process: their worker processes are tests/robot/test_same_seed.py's
    args = ["demo", "--out", str(out), "--participants", "2", "--trials", "1", "--no-progress",
            "--workers", "1"]
    assert main(args) == 0
    runs = sorted(p.name for p in (out / "data" / "derivatives" / "tart-robot").glob("sub-*"))
    assert runs == sorted(f"sub-{s}msim{p}s7" for s in ("variance", "random", "yoto")
                          for p in ("01", "02"))
    people = read_table(next(out.rglob("sub-sim01_ses-01_task-fabric4afc_beh.tsv")), TRIALS)
    assert set(people["agent_kind"]) == {"simulated"} and len(people) == 1
    robot = read_table(next(out.rglob("sub-variancemsim01s7_task-fabric4afc_beh.tsv")), TRIALS)
    # matched: the participant's layouts and touch budgets
    assert robot["matched_to"].tolist() == ["sim01"]
    assert robot["n_touches"].tolist() == people["n_touches"].clip(lower=5).tolist()
    html = (out / "report" / "report.html").read_text(encoding="utf-8")
    table2 = (out / "report" / "tables" / "table2_accuracy.md").read_text()
    assert "| Simulated participants | Variance | Random | YOTO |" in table2
    assert "SIMULATED" in html and "Simulated participants" in html
    assert (out / "report" / "tables" / "stats_mcnemar.csv").exists()
    assert (out / "report" / "tables" / "js_simulated_strategy.csv").exists()
    # each participant's way of exploring, fitted and shown
    assert next((out / "data" / "derivatives" / "exploration").glob("*_exploration.tsv"))
    assert (out / "report" / "tables" / "exploration_parameters_simulated.csv").exists()
    assert "demo done" in capsys.readouterr().out
    # a rerun skips the finished robot trials (its report is the first one's: not drawn again)
    monkeypatch.setattr(pipeline, "_analyze", lambda data, report: None)
    assert main(args) == 0
    assert "0 trial(s) run, 6 already done" in capsys.readouterr().out
