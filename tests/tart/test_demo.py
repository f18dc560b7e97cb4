"""``tart demo``: design, simulated participants, matched robot runs, and a report with both."""

from __future__ import annotations

import pytest

pytest.importorskip("taxim")

from protocols import TRIALS, read_table
from tart.cli import main

pytestmark = [pytest.mark.slow, pytest.mark.sim]


def test_demo_compares_simulated_participants_with_matched_robots(tmp_path, monkeypatch,
                                                                   capsys):
    monkeypatch.setenv("TART_CACHE_DIR", str(tmp_path / "cache"))
    out = tmp_path / "demo"
    args = ["demo", "--out", str(out), "--participants", "2", "--trials", "2", "--no-progress"]
    assert main(args) == 0
    runs = sorted(p.name for p in (out / "data" / "derivatives" / "tart-robot").glob("sub-*"))
    assert runs == sorted(f"sub-{s}msim{p}s7" for s in ("variance", "random", "yoto")
                          for p in ("01", "02"))
    people = read_table(next(out.rglob("sub-sim01_ses-01_task-fabric4afc_beh.tsv")), TRIALS)
    assert set(people["agent_kind"]) == {"simulated"} and len(people) == 2
    robot = read_table(next(out.rglob("sub-variancemsim01s7_task-fabric4afc_beh.tsv")), TRIALS)
    # matched: the participant's layouts and touch budgets
    assert robot["matched_to"].tolist() == ["sim01", "sim01"]
    assert robot["n_touches"].tolist() == people["n_touches"].clip(lower=5).tolist()
    html = (out / "report" / "report.html").read_text(encoding="utf-8")
    table2 = (out / "report" / "tables" / "table2_accuracy.md").read_text()
    assert "| Simulated participants | Variance | Random | YOTO |" in table2
    assert "SIMULATED" in html and "Simulated participants" in html
    assert (out / "report" / "tables" / "stats_mcnemar.csv").exists()
    assert (out / "report" / "tables" / "js_simulated_strategy.csv").exists()
    assert "demo done" in capsys.readouterr().out
    # a rerun skips the finished robot trials
    assert main(args) == 0
    assert "0 trial(s) run, 12 already done" in capsys.readouterr().out
