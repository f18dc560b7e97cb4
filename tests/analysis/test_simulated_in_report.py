"""``tart analyze`` keeps simulated participants apart from humans (own column, label, tables)."""

from __future__ import annotations

import shutil

from analysis.report import build_report
from study.design_files import write_study_design
from tart.cli import main

FABRICS = ["F01", "F02", "F03", "F04", "F05", "F06", "F07", "F08"]


def test_analyze_keeps_simulated_participants_apart(small_records, tmp_path):
    data = tmp_path / "data"
    shutil.copytree(small_records, data)
    design = tmp_path / "design"
    write_study_design(FABRICS, 2, 3, design)
    assert main(["simulate", "participants", "--design", str(design), "--n", "2", "--seed",
                 "1", "--out", str(data)]) == 0
    report = build_report(data)
    table2 = next(i for s in report.sections for i in s.items if i.name == "table2_accuracy")
    assert list(table2.display.columns[:2]) == ["Humans", "Simulated participants"]
    assert table2.display.loc["Agents / trials", "Simulated participants"] == "2 / 64"
    parts = next(i for s in report.sections for i in s.items
                 if i.name == "accuracy_participants")
    kinds = dict(zip(parts.display["Participant"], parts.display["Kind"], strict=True))
    assert kinds["sim01"] == "simulated" and kinds["01"] == "human"
    names = {i.name for s in report.sections for i in s.items}
    assert {"confusion_humans", "confusion_simulated", "js_inter_participant",
            "js_inter_simulated", "touches_per_trial_simulated"} <= names
    assert any("SIMULATED" in n for n in report.notes)
    excluded = build_report(data, simulated="exclude")
    table2 = next(i for s in excluded.sections for i in s.items if i.name == "table2_accuracy")
    assert "Simulated participants" not in table2.display.columns


def _mixed_records(small_records, tmp_path):
    """``small_records`` (3 humans × 16 trials) plus 2 simulated participants × 4 trials."""
    from pathlib import Path

    data = tmp_path / "mixed"
    shutil.copytree(small_records, data)
    demo = Path(__file__).parent / "data" / "demo-small" / "data"
    for sub in ("sub-sim01", "sub-sim02"):
        shutil.copytree(demo / sub, data / sub)
    return data


def test_simulated_rule_note_survives_loading(small_records, tmp_path):
    # issue 22: load_records made `notes` twice, so the --simulated note was thrown away.
    from analysis.load import load_records

    data = _mixed_records(small_records, tmp_path)
    # 2 simulated participants × 4 trials = 8 left out; 3 humans × 16 design trials = 48
    # (their touches go with them: no "belong to no completed trial" note for them)
    excluded = load_records(data, simulated="exclude")
    assert excluded.notes == ["8 simulated-participant trial(s) left out (--simulated exclude)."]
    assert set(excluded.trials["agent_kind"]) == {"human", "robot"}
    assert not excluded.touches["agent"].isin(["sim01", "sim02"]).any()
    only = load_records(data, simulated="only")
    assert only.notes == ["48 human trial(s) left out (--simulated only)."]
    assert load_records(data).notes == []  # nothing left out, nothing said


def test_simulated_rule_note_in_report(small_records, tmp_path):
    data = _mixed_records(small_records, tmp_path)
    out = tmp_path / "report"
    assert main(["analyze", str(data), "--out", str(out), "--no-figures",
                 "--simulated", "exclude"]) == 0
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "8 simulated-participant trial(s) left out (--simulated exclude)." in html
