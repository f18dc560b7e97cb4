"""A session's data folder is a BIDS dataset the validator accepts.

The sessions are driven the way the GUI drives them (``SessionRunner.press``, as in
test_session.py; the PsychoPy window's own end-to-end test validates its folder too
where the validator is installed): the design written into the data folder, a
screening passed on the screen, a correction, a quit mid-trial and a resume, a
video-coding import, and a blinded second participant whose failed screening was
overridden. Without ``bids-validator`` the checks of the BIDS rules that hold in
Python still run.
"""

from __future__ import annotations

import json

import pytest

from protocols import DESIGN, DesignRow, RecordError, read_sidecar, read_table, write_table
from study.coding import import_video_coding
from study.design_files import write_study_design
from study.session import SessionRunner
from tests.bids_validator import MISSING, describe, find_validator, issue_summary, validate

FIRST = [("y", 1), ("space", 10), ("0", 10.5), ("1", 12), ("l", 13), ("2", 14), ("a", 15),
         ("3", 15.5), ("return", 16), ("c", 17), ("4", 17.2), ("return", 17.4),
         ("space", 20), ("3", 21), ("p", 22), ("p", 25), ("4", 26), ("a", 28), ("1", 28.5),
         ("return", 29), ("space", 30), ("2", 31), ("escape", 32), ("y", 33)]
RESUMED = [("space", 40), ("0", 41), ("3", 42), ("a", 44), ("3", 44.5), ("return", 45)]
CODED = "trial,object,start,stop\n1,0,0.5,2.0\n1,1,2.0,3.0\n2,3,1,2\n3,0,1,2\n3,3,2,4\n"


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    root = tmp_path_factory.mktemp("sessions")
    data = root / "data"
    write_study_design(fabrics=["F01", "F02", "F03", "F04", "F05"], participants=2, seed=3,
                       out=data)
    runner = SessionRunner(data, "01", "01", wall=lambda: 1000.0)
    for key, t in FIRST:
        runner.press(key, t)
    runner.close()
    runner = SessionRunner(data, "01", "01", resume=True, wall=lambda: 2000.0)
    for key, t in RESUMED:
        runner.press(key, t)
    runner.close()
    (root / "coded.csv").write_text(CODED)
    import_video_coding(root / "coded.csv", data, "01", "01")
    runner = SessionRunner(data, "02", "01", blind=True, wall=lambda: 3000.0)
    runner.record_screening(False, "corrected vision, PI approved")
    for key, t in [("space", 10), ("1", 11), ("0", 12), ("a", 13), ("2", 13.5),
                   ("return", 14)]:
        runner.press(key, t)
    runner.close()
    return data


def test_the_folder_holds_what_was_keyed(data):
    beh = data / "sub-01" / "ses-01" / "beh"
    trials = read_table(beh / "sub-01_ses-01_task-fabric4afc_beh.tsv")
    assert trials["response"].tolist() == [4, 1, 3]  # trial 1 corrected 3 -> 4
    touches = read_table(beh / "sub-01_ses-01_task-fabric4afc_events.tsv")
    assert sorted(set(touches["source"])) == ["live", "video"]
    side = read_sidecar(beh / "sub-01_ses-01_task-fabric4afc_beh.tsv")
    assert [a["reason"] for a in side["AbortedAttempts"]] == ["quit"]
    assert "VideoCoding" in side and side["Screening"]["passed"] is True


def test_participants_tsv_lists_every_participant_with_their_screening(data):
    assert (data / "participants.tsv").read_text() == (
        "participant_id\tagent_kind\tscreening\n"
        "sub-01\thuman\tpassed\n"
        "sub-02\thuman\toverridden\n")


def test_every_column_is_described_and_events_begin_with_onset_duration(data):
    tables = sorted(data.rglob("*.tsv"))
    assert len(tables) == 8  # 2 x (beh, events, design), canonical design, participants
    for table in tables:
        header = table.read_text().split("\n", 1)[0].split("\t")
        side = json.loads(table.with_suffix(".json").read_text())
        assert all(isinstance(side.get(c), dict) and side[c]["Description"] for c in header), (
            table)
        if table.name.endswith("_events.tsv"):
            assert header[:2] == ["onset", "duration"]
            assert all(isinstance(v, dict) for v in side.values())  # BIDS: each an object
    ignored = (data / ".bidsignore").read_text().splitlines()
    for pattern in ("*_log.jsonl", "*_setupsheet.txt", "*_design.tsv", "*_setup.html"):
        assert pattern in ignored


def test_the_bids_validator_accepts_the_session_folder(data):
    validator = find_validator()
    if validator is None:
        pytest.skip(MISSING)
    report = validate(data, validator)
    found = issue_summary(report)
    assert found["errors"] == {}, describe(report)
    # the one warning left is the lab's to fix: who the authors are (dataset_description)
    assert set(found["warnings"]) <= {"NO_AUTHORS"}, describe(report)
    assert report["summary"]["subjects"] == ["01", "02"]
    assert report["summary"]["tasks"] == ["fabric4afc"]


def test_a_participants_file_the_suite_cannot_update_stops_before_any_record(tmp_path, capsys):
    from tart.cli import main

    data = tmp_path / "data"
    data.mkdir()
    (data / "participants.tsv").write_text("subject\tage\n01\t30\n")  # no participant_id
    design = write_table(tmp_path / "design.tsv",
                         [DesignRow("01", 1, 1, "F1", "F2", "F1", "F3", "F4", 2)], DESIGN)
    with pytest.raises(RecordError, match=r"participants.tsv: row 1: no participant_id"):
        SessionRunner(data, "01", "01", design, screening_required=False)
    assert not (data / "sub-01").exists()
    write_study_design(fabrics=["F01", "F02", "F03", "F04", "F05"], participants=1, seed=3,
                       out=tmp_path / "design")
    assert main(["simulate", "participants", "--design", str(tmp_path / "design"), "--n", "1",
                 "--out", str(data)]) == 2
    assert "participants.tsv: row 1: no participant_id column" in capsys.readouterr().err
    assert not list(data.glob("sub-*"))
