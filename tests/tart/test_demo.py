"""``tart demo``: design, simulated participants, matched robot runs, and a report with both."""

from __future__ import annotations

import shutil

import pytest

pytest.importorskip("taxim")

from protocols import TRIALS, read_table
from tart import pipeline
from tart.cli import main
from tests.tart.conftest import DEMO_ARGS, three_touch_similarity

pytestmark = [pytest.mark.slow, pytest.mark.sim]


def test_demo_compares_simulated_participants_with_matched_robots(demo):
    runs = sorted(p.name for p in (demo / "data" / "derivatives" / "tart-robot").glob("sub-*"))
    assert runs == sorted(f"sub-{s}msim{p}s7" for s in ("variance", "random", "yoto")
                          for p in ("01", "02"))
    people = read_table(next(demo.rglob("sub-sim01_ses-01_task-fabric4afc_beh.tsv")), TRIALS)
    assert set(people["agent_kind"]) == {"simulated"} and len(people) == 1
    robot = read_table(next(demo.rglob("sub-variancemsim01s7_task-fabric4afc_beh.tsv")), TRIALS)
    # matched: the participant's layouts and touch budgets
    assert robot["matched_to"].tolist() == ["sim01"]
    assert robot["n_touches"].tolist() == people["n_touches"].clip(lower=5).tolist()
    html = (demo / "report" / "report.html").read_text(encoding="utf-8")
    table2 = (demo / "report" / "tables" / "table2_accuracy.md").read_text()
    assert "| Simulated participants | Variance | Random | YOTO |" in table2
    assert "SIMULATED" in html and "Simulated participants" in html
    assert (demo / "report" / "tables" / "stats_mcnemar.csv").exists()
    assert (demo / "report" / "tables" / "js_simulated_strategy.csv").exists()
    # each participant's way of exploring, fitted and shown
    assert next((demo / "data" / "derivatives" / "exploration").glob("*_exploration.tsv"))
    assert (demo / "report" / "tables" / "exploration_parameters_simulated.csv").exists()
    assert "demo done" in (demo.parent / "stdout.txt").read_text(encoding="utf-8")


def test_a_demo_rerun_skips_the_finished_robot_trials(demo, tmp_path, monkeypatch, capsys):
    out = tmp_path / "demo"
    shutil.copytree(demo, out)  # the shared demo and its cache are only read
    shutil.copytree(demo.parent / "cache", tmp_path / "cache")
    monkeypatch.setenv("TART_CACHE_DIR", str(tmp_path / "cache"))
    three_touch_similarity(monkeypatch)  # as the first run, whose touches are cached
    # its report is the first run's: not drawn again
    monkeypatch.setattr(pipeline, "_analyze", lambda data, report: None)
    assert main(["demo", "--out", str(out), *DEMO_ARGS]) == 0
    assert "0 trial(s) run, 6 already done" in capsys.readouterr().out
