"""Folders of earlier versions read unchanged; ``tart records upgrade`` makes them BIDS.

The old layout is ``tests/analysis/data/demo-small``: the records ``tart demo
--participants 2 --trials 4`` wrote before the BIDS layout (robot runs under
``robot/<run>/run-<run>_...``, touches beginning ``agent, session, trial``, column
dictionaries under ``Columns``, no dataset files), committed as it was written.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

from protocols import TOUCHES, TRIALS, find_records, read_sidecar, read_table, robot_path
from protocols.upgrade import upgrade_records
from tart.cli import main
from tests.bids_validator import describe, find_validator, issue_summary, validate

OLD = Path(__file__).resolve().parents[1] / "analysis" / "data" / "demo-small"
RUNS = sorted(f"{s}msim{p}s7" for s in ("variance", "random", "yoto") for p in ("01", "02"))


def by_agent(root: Path, table: str) -> dict[str, pd.DataFrame]:
    """Every record of one table under ``root``, by agent, rows in file order."""
    frames = [read_table(p) for p in find_records(root)[table]]
    frame = pd.concat(frames, ignore_index=True)
    return {agent: part.reset_index(drop=True) for agent, part in frame.groupby("agent")}


def analyze(data: Path, out: Path) -> dict[str, bytes]:
    assert main(["analyze", str(data), "--out", str(out), "--no-figures"]) == 0
    return {p.name: p.read_bytes() for p in sorted((out / "tables").iterdir())}


@pytest.fixture
def old(tmp_path):
    folder = tmp_path / "demo"
    shutil.copytree(OLD, folder)
    return folder


def test_the_fixture_is_in_the_old_layout():
    # what the old code wrote, so the tests below read what labs have on disk
    events = OLD / "data" / "robot" / "yotomsim01s7" / "run-yotomsim01s7_task-fabric4afc_events.tsv"
    assert events.read_text().split("\n", 1)[0].split("\t")[:5] == [
        "agent", "session", "trial", "onset", "duration"]
    assert "Columns" in json.loads(events.with_suffix(".json").read_text())
    assert not (OLD / "data" / "dataset_description.json").exists()


def test_old_and_upgraded_folders_give_the_same_records_and_tables(old, tmp_path, capsys):
    before = {t: by_agent(old / "data", t) for t in ("trials", "touches", "rounds")}
    tables_old = analyze(old / "data", tmp_path / "report-old")
    assert main(["records", "upgrade", str(old)]) == 0
    assert "moved 18 file(s)" in capsys.readouterr().out  # 6 runs x trials, touches, rounds
    assert not (old / "data" / "robot").exists()
    for run in RUNS:
        path = robot_path(old / "data", run, "events")
        assert path == (old / "data" / "derivatives" / "tart-robot" / f"sub-{run}" / "beh" /
                        f"sub-{run}_task-fabric4afc_events.tsv")
        assert path.read_text().split("\n", 1)[0].split("\t") == TOUCHES.column_names
        side = read_sidecar(path)
        assert side["Provenance"]["version"] == "0.1.0"  # the run's own provenance, kept
        assert side["Upgraded"]["from"] == f"run-{run}_task-fabric4afc_events.tsv"
        assert side["onset"]["Units"] == "s" and "Columns" not in side
    trials = read_sidecar(robot_path(old / "data", "variancemsim01s7", "beh"))
    assert set(trials["Provenance"]["trajectories"]) == {"1", "2", "3", "4"}
    human = next((old / "data").rglob("sub-sim01_ses-01_task-fabric4afc_events.tsv"))
    assert human.read_text().split("\n", 1)[0].split("\t")[:2] == ["onset", "duration"]
    assert (old / "data" / "participants.tsv").read_text() == (
        "participant_id\tagent_kind\tscreening\nsub-sim01\tsimulated\tn/a\n"
        "sub-sim02\tsimulated\tn/a\n")
    after = {t: by_agent(old / "data", t) for t in ("trials", "touches", "rounds")}
    for table in before:
        assert sorted(before[table]) == sorted(after[table])
        for agent, frame in before[table].items():
            pd.testing.assert_frame_equal(frame, after[table][agent], check_exact=True)
    # `tart analyze`: every table the same, byte for byte
    assert analyze(old / "data", tmp_path / "report-new") == tables_old
    # a second upgrade has nothing left to do
    assert main(["records", "upgrade", str(old)]) == 0
    assert "moved 0 file(s)" in capsys.readouterr().out


def test_a_dry_run_changes_nothing(old, capsys):
    before = {p: p.read_bytes() for p in sorted(old.rglob("*")) if p.is_file()}
    assert main(["records", "upgrade", str(old / "data"), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "would move 18 file(s)" in out and "would rewrite 4 table(s)" in out
    assert {p: p.read_bytes() for p in sorted(old.rglob("*")) if p.is_file()} == before


def test_a_run_in_the_old_layout_continues_there_until_upgraded(old):
    legacy = (old / "data" / "robot" / "randommsim01s7" /
              "run-randommsim01s7_task-fabric4afc_beh.tsv")
    assert robot_path(old / "data", "randommsim01s7", "beh") == legacy
    assert robot_path(old / "data", "newrun", "beh").parts[-4:-2] == ("tart-robot", "sub-newrun")


def test_a_run_in_both_layouts_is_refused_and_nothing_is_lost(old, capsys):
    legacy = old / "data" / "robot" / "yotomsim02s7"
    new = old / "data" / "derivatives" / "tart-robot" / "sub-yotomsim02s7" / "beh"
    new.mkdir(parents=True)
    target = new / "sub-yotomsim02s7_task-fabric4afc_beh.tsv"
    shutil.copy(legacy / "run-yotomsim02s7_task-fabric4afc_beh.tsv", target)
    assert main(["records", "upgrade", str(old)]) == 2
    err = capsys.readouterr().err
    assert f"{target}: exists already" in err and str(legacy) in err
    assert (legacy / "run-yotomsim02s7_task-fabric4afc_beh.tsv").exists()
    assert len(read_table(target, TRIALS)) == 4


def test_the_upgraded_folder_is_valid_bids(old):
    validator = find_validator()
    if validator is None:
        pytest.skip("bids-validator is not installed (.ci/run installs it with npm)")
    upgrade_records(old)
    for folder in (old / "data", old / "data" / "derivatives" / "tart-robot"):
        report = validate(folder, validator)
        found = issue_summary(report)
        assert not found["errors"], describe(report)
        assert "CUSTOM_COLUMN_WITHOUT_DESCRIPTION" not in found["warnings"], describe(report)


@pytest.mark.sim
def test_an_interrupted_run_of_the_old_layout_resumes_there_with_the_same_trial(old):
    pytest.importorskip("taxim")
    from robot.execution.driver import run_protocol

    # the demo's YOTO run for sim02 as if killed before its 4th trial was written
    run = old / "data" / "robot" / "yotomsim02s7"
    before = {p.name: read_table(p) for p in sorted(run.glob("*.tsv"))}
    for path in run.glob("*.tsv"):
        header, *rows = path.read_text().splitlines()
        column = header.split("\t").index("trial")
        path.write_text("\n".join([header, *(r for r in rows if r.split("\t")[column] != "4")])
                        + "\n")
    summary = run_protocol(old / "robot-demo.yaml", old / "data", matched_to=old / "data",
                           progress=False, workers=1)
    assert (summary.trials_run, summary.trials_skipped) == (1, 23)  # found in the old layout
    assert not (old / "data" / "derivatives").exists()  # continued where it began
    assert "/robot/" in (old / "data" / ".bidsignore").read_text().splitlines()
    for name, frame in before.items():
        again = read_table(run / name)
        numbers = [c for c in frame.columns if frame[c].dtype == float and c != "compute_s"]
        exact = [c for c in frame.columns if c not in numbers and c != "compute_s"]
        pd.testing.assert_frame_equal(again[exact], frame[exact], check_exact=True)
        # the learner's floats: to 1e-4 relative across instruction sets (choices exact)
        pd.testing.assert_frame_equal(again[numbers], frame[numbers], rtol=1e-4)
