"""The data folder of ``tart demo`` is a BIDS dataset the validator accepts, robot runs and all.

The demo is tests/tart/conftest.py's (2 simulated participants, 1 trial each: 6 matched
robot trials), made once for the run and shared with tests/tart/test_demo.py. The raw dataset
(participants) and the robot runs' derivative dataset are each validated on their own:
the validator skips ``derivatives/`` when it checks the raw one. The exploration fits'
derivative (``tart fit exploration``: group-level tables, no ``sub-*`` folder) is only
checked for its description: the validator's quick check wants a subject folder.
"""

from __future__ import annotations

import json

import pytest

pytest.importorskip("taxim")

from tests.bids_validator import (
    MISSING,
    describe,
    find_validator,
    issue_summary,
    validate,
)

pytestmark = [pytest.mark.slow, pytest.mark.sim]


@pytest.fixture(scope="module")
def data(demo):
    return demo / "data"


def test_the_demo_folder_is_a_dataset_with_a_robot_derivative(data):
    robot = data / "derivatives" / "tart-robot"
    description = json.loads((robot / "dataset_description.json").read_text())
    assert description["DatasetType"] == "derivative"
    assert sorted(p.name for p in robot.glob("sub-*")) == [
        f"sub-{s}msim{p}s7" for s in ("random", "variance", "yoto") for p in ("01", "02")]
    assert (data / "participants.tsv").read_text() == (
        "participant_id\tagent_kind\tscreening\n"
        "sub-sim01\tsimulated\tn/a\nsub-sim02\tsimulated\tn/a\n")
    for table in data.rglob("*.tsv"):
        header = table.read_text().split("\n", 1)[0].split("\t")
        side = json.loads(table.with_suffix(".json").read_text())
        assert all(side[c]["Description"] for c in header), table
        if table.name.endswith("_events.tsv"):
            assert header[:2] == ["onset", "duration"], table


def test_the_exploration_fit_is_a_derivative_dataset_of_its_own(data):
    fits = data / "derivatives" / "exploration"
    description = json.loads((fits / "dataset_description.json").read_text())
    assert description["DatasetType"] == "derivative"
    assert [g["Name"] for g in description["GeneratedBy"]] == ["tart"]
    assert "*_exploration.tsv" in (fits / ".bidsignore").read_text().splitlines()


@pytest.mark.parametrize("dataset", ["raw", "robot derivative"])
def test_the_bids_validator_accepts_the_demo_folder(data, dataset):
    validator = find_validator()
    if validator is None:
        pytest.skip(MISSING)
    folder = data if dataset == "raw" else data / "derivatives" / "tart-robot"
    report = validate(folder, validator)
    found = issue_summary(report)
    assert found["errors"] == {}, describe(report)
    assert set(found["warnings"]) <= {"NO_AUTHORS"}, describe(report)
    subjects = ["sim01", "sim02"] if dataset == "raw" else [
        f"{s}msim{p}s7" for s in ("random", "variance", "yoto") for p in ("01", "02")]
    assert sorted(report["summary"]["subjects"]) == subjects
