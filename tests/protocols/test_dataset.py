"""A data folder's BIDS files: written once, a lab's edits kept, participants.tsv kept in step.

Expected contents are written out by hand from the BIDS specification (1.9:
``dataset_description.json`` requires ``Name`` and ``BIDSVersion``; a derivative
needs ``DatasetType: derivative`` and ``GeneratedBy``; ``participants.tsv``'s first
column is ``participant_id`` = ``sub-<label>``).
"""

from __future__ import annotations

import json

import pytest

from protocols import RecordError, TartError, __version__
from protocols.dataset import (
    BIDS_VERSION,
    ensure_dataset,
    ensure_robot_derivative,
    participant_screening,
    read_participants,
    register_participant,
    update_participant,
)


def files(root):
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*"))
            if p.is_file() and p.name != ".participants.lock"}


def test_a_new_data_folder_becomes_a_raw_bids_dataset_once(tmp_path):
    root = tmp_path / "data"
    ensure_dataset(root)
    description = json.loads((root / "dataset_description.json").read_text())
    assert description == {
        "Name": "Fabric recognition by touch (TART, task fabric4afc)", "BIDSVersion": "1.9.0",
        "DatasetType": "raw", "GeneratedBy": [
            {"Name": "tart", "Version": __version__,
             "Description": "the records of the study's sessions"}]}
    assert BIDS_VERSION == "1.9.0"
    readme = (root / "README.md").read_text()
    assert len(readme.encode()) > 150  # the validator's README_FILE_SMALL bound
    assert "Authors" in readme and "derivatives/tart-robot/" in readme
    ignored = [line for line in (root / ".bidsignore").read_text().splitlines()
               if line and not line.startswith("#")]
    assert ignored == ["*_log.jsonl", "*_setupsheet.txt", "*_design.tsv", "*_design.json",
                       "*_setup.html", "/robot/"]
    before = files(root)
    ensure_dataset(root, name="another name")  # a second call changes nothing
    assert files(root) == before


def test_a_labs_own_dataset_files_are_kept(tmp_path):
    root = tmp_path / "data"
    root.mkdir()
    lab = {"Name": "Silk study", "BIDSVersion": "1.8.0", "Authors": ["A. Lab", "B. Lab"],
           "GeneratedBy": [{"Name": "labtool"}]}
    (root / "dataset_description.json").write_text(json.dumps(lab))
    (root / "README").write_text("Our study.\n")
    (root / ".bidsignore").write_text("notes/\n*_log.jsonl\n")
    ensure_dataset(root)
    ensure_dataset(root)
    description = json.loads((root / "dataset_description.json").read_text())
    assert {k: v for k, v in description.items() if k != "GeneratedBy"} == {
        k: v for k, v in lab.items() if k != "GeneratedBy"}
    assert [g["Name"] for g in description["GeneratedBy"]] == ["labtool", "tart"]  # added once
    assert not (root / "README.md").exists()  # BIDS allows one README
    ignore = (root / ".bidsignore").read_text().splitlines()
    assert ignore[:2] == ["notes/", "*_log.jsonl"] and ignore.count("*_log.jsonl") == 1
    assert "*_setupsheet.txt" in ignore


def test_a_malformed_description_is_named(tmp_path):
    root = tmp_path / "data"
    root.mkdir()
    (root / "dataset_description.json").write_text("{not json")
    with pytest.raises(TartError, match=r"dataset_description.json: not valid JSON"):
        ensure_dataset(root)


def test_the_robot_runs_are_a_derivative_dataset(tmp_path):
    folder = ensure_robot_derivative(tmp_path / "data")
    assert folder == tmp_path / "data" / "derivatives" / "tart-robot"
    description = json.loads((folder / "dataset_description.json").read_text())
    assert description["DatasetType"] == "derivative"
    assert description["GeneratedBy"][0]["Name"] == "tart"
    ignored = [line for line in (folder / ".bidsignore").read_text().splitlines()
               if line and not line.startswith("#")]
    assert ignored == ["*_rounds.tsv", "*_rounds.json", "*_aborted.json", "/classify/"]
    assert (tmp_path / "data" / "dataset_description.json").exists()  # and its raw dataset


def test_participants_rows_are_set_and_a_labs_columns_kept(tmp_path):
    root = tmp_path / "data"
    root.mkdir()
    (root / "participants.tsv").write_text(
        "participant_id\tage\thandedness\nsub-01\t34\tleft\nsub-02\t27\tright\n")
    (root / "participants.json").write_text(json.dumps({"age": {"Description": "years",
                                                                "Units": "year"}}))
    update_participant(root, "02", "human", "overridden")
    update_participant(root, "sim1", "simulated")
    assert (root / "participants.tsv").read_text() == (
        "participant_id\tage\thandedness\tagent_kind\tscreening\n"
        "sub-01\t34\tleft\tn/a\tn/a\n"
        "sub-02\t27\tright\thuman\toverridden\n"
        "sub-sim1\tn/a\tn/a\tsimulated\tn/a\n")
    dictionary = json.loads((root / "participants.json").read_text())
    assert dictionary["age"] == {"Description": "years", "Units": "year"}
    assert set(dictionary["agent_kind"]["Levels"]) == {"human", "simulated"}
    assert set(dictionary["screening"]["Levels"]) == {"passed", "overridden"}


@pytest.mark.parametrize(("text", "fault"), [
    ("subject\tage\n01\t3\n", "participants.tsv: row 1: no participant_id column"),
    ("participant_id\tage\nsub-01\n", "participants.tsv: row 2: 1 cells, but the header has 2"),
    ("participant_id\nP01\n", "participants.tsv: row 2: column 'participant_id': 'P01' is not"),
    ("participant_id\tagent_kind\nsub-01\trobot\n",
     "participants.tsv: row 2: column 'agent_kind': 'robot' is not one of human, simulated"),
])
def test_a_bad_participants_file_is_located(tmp_path, text, fault):
    root = tmp_path / "data"
    root.mkdir()
    (root / "participants.tsv").write_text(text)
    with pytest.raises(RecordError, match=fault):
        read_participants(root)
    with pytest.raises(RecordError):
        update_participant(root, "01", "human")
    assert (root / "participants.tsv").read_text() == text  # untouched


def test_screening_over_sessions(tmp_path):
    root = tmp_path / "data"

    def session(label, screening):
        beh = root / "sub-01" / f"ses-{label}" / "beh"
        beh.mkdir(parents=True)
        stem = f"sub-01_ses-{label}_task-fabric4afc_beh"
        (beh / f"{stem}.tsv").write_text("")
        (beh / f"{stem}.json").write_text(json.dumps({"Screening": screening}))

    assert participant_screening(root, "01") is None
    session("01", None)  # run without screening
    assert participant_screening(root, "01") is None
    session("02", {"passed": True, "override_reason": None})
    assert participant_screening(root, "01") == "passed"
    session("03", {"passed": False, "override_reason": "corrected vision"})
    assert participant_screening(root, "01") == "overridden"
    register_participant(root, "01", "human")
    assert read_participants(root)["screening"].tolist() == ["overridden"]
