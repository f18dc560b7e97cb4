"""The data folder of ``tart demo`` is a BIDS dataset the validator accepts, robot runs and all.

A small demo (1 simulated participant, 2 trials: 6 matched robot trials, the model's
fewest epochs and samples, no report) keeps this to a few seconds. The raw dataset
(participants) and the robot runs' derivative dataset are each validated on their own:
the validator skips ``derivatives/`` when it checks the raw one.
"""

from __future__ import annotations

import json

import pytest

pytest.importorskip("taxim")

from tart.cli import main
from tests.bids_validator import (
    MISSING,
    describe,
    find_validator,
    issue_summary,
    validate,
)

pytestmark = [pytest.mark.slow, pytest.mark.sim]


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    from robot.survey import difficulty
    from tart import pipeline

    root = tmp_path_factory.mktemp("demo")
    monkeypatch = pytest.MonkeyPatch()
    monkeypatch.setenv("TART_CACHE_DIR", str(root / "cache"))
    # not under test, and most of a small demo's time: the report, and step 2's 12 touches
    # of each fabric (as tests/robot/test_same_seed.py does)
    monkeypatch.setattr(pipeline, "_analyze", lambda data, report: None)
    measure = difficulty.measure_difficulty
    monkeypatch.setattr(difficulty, "measure_difficulty",
                        lambda sensor, fabrics, **kw: measure(sensor, fabrics,
                                                              **{**kw, "touches": 3}))
    monkeypatch.setattr(pipeline, "_PROTOCOL", pipeline._PROTOCOL + (
        "  rotations: 2\n  reference_copies: 2\n  mc_samples: 3\n  epochs_initial: 1\n"
        "  epochs_per_round: 1\n"))
    try:
        assert main(["demo", "--out", str(root / "demo"), "--participants", "1", "--trials",
                     "2", "--no-progress", "--workers", "1"]) == 0
    finally:
        monkeypatch.undo()
    return root / "demo" / "data"


def test_the_demo_folder_is_a_dataset_with_a_robot_derivative(data):
    robot = data / "derivatives" / "tart-robot"
    description = json.loads((robot / "dataset_description.json").read_text())
    assert description["DatasetType"] == "derivative"
    assert sorted(p.name for p in robot.glob("sub-*")) == [
        "sub-randommsim01s7", "sub-variancemsim01s7", "sub-yotomsim01s7"]
    assert (data / "participants.tsv").read_text() == (
        "participant_id\tagent_kind\tscreening\nsub-sim01\tsimulated\tn/a\n")
    for table in data.rglob("*.tsv"):
        header = table.read_text().split("\n", 1)[0].split("\t")
        side = json.loads(table.with_suffix(".json").read_text())
        assert all(side[c]["Description"] for c in header), table
        if table.name.endswith("_events.tsv"):
            assert header[:2] == ["onset", "duration"], table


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
    subjects = ["sim01"] if dataset == "raw" else [
        "randommsim01s7", "variancemsim01s7", "yotomsim01s7"]
    assert sorted(report["summary"]["subjects"]) == subjects
