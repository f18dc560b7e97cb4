"""Readers and writers of the record tables: round trips and located error reports."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from protocols import (
    DESIGN,
    ROUNDS,
    TOUCHES,
    TRIALS,
    DesignRow,
    RecordError,
    TouchRecord,
    TrialRecord,
    read_sidecar,
    read_table,
    records_from_frame,
    write_table,
)
from protocols.records import CLASSIFY, PARTICIPANTS, SCHEMAS
from protocols.tsv import schema_for_path, sidecar_extras

HEADER_TOUCHES = "agent\tsession\ttrial\tonset\tduration\tobject\tsource\n"
"""The touches header before the force columns and the BIDS order (old files, still read)."""
HEADER_TOUCHES_NOW = ("onset\tduration\tagent\tsession\ttrial\tobject\tsource\tforce_n"
                      "\tpeak_force_n\tforce_threshold_n\tdepth_mm\n")
"""Written out by hand from ARCHITECTURE.md and BIDS: an events file begins onset, duration."""


def touch(agent, session, trial, onset, duration, obj, source, **forces):
    """A touch in the argument order of the old column order, which the tests' rows use."""
    return TouchRecord(onset=onset, duration=duration, agent=agent, session=session,
                       trial=trial, object=obj, source=source, **forces)


def human_trial(**changes):
    base = dict(agent="01", agent_kind="human", strategy=None, matched_to=None, session="01",
                trial=1, design_trial=3, reference="F01", comparison_1="F02",
                comparison_2="F01", comparison_3="F03", comparison_4="F04", match_position=2,
                response=2, correct=1, n_touches=7, response_time=41.25)
    base.update(changes)
    return TrialRecord(**base)


def test_round_trip_keeps_every_value(tmp_path):
    path = tmp_path / "sub-01_ses-01_task-fabric4afc_beh.tsv"
    records = [human_trial(), human_trial(trial=2, response=None, correct=0,
                                          response_time=None)]
    write_table(path, records, TRIALS, {"seed": 5})
    assert records_from_frame(read_table(path), TRIALS) == records


def test_file_format_is_the_contract(tmp_path):
    path = tmp_path / "run-a_task-fabric4afc_events.tsv"
    write_table(path, [touch("a", "a", 1, 0.1, 2.0, 3, "robot")], TOUCHES)
    # Written out by hand from ARCHITECTURE.md: tab separated, header row, n/a.
    row = "0.1\t2.0\ta\ta\t1\t3\trobot\tn/a\tn/a\tn/a\tn/a\n"
    assert path.read_text() == HEADER_TOUCHES_NOW + row
    side = json.loads(path.with_suffix(".json").read_text())
    assert side["Provenance"]["tool"] == "tart"
    # BIDS: the sidecar is the data dictionary, one top-level entry per column
    assert list(side)[:11] == HEADER_TOUCHES_NOW.split()
    assert side["onset"]["Units"] == "s"
    assert side["peak_force_n"]["Units"] == "N"
    assert side["depth_mm"]["Units"] == "mm"
    assert set(side["source"]["Levels"]) == {"live", "video", "robot"}
    assert set(side["object"]["Levels"]) == {"0", "1", "2", "3", "4"}
    assert side["object"]["Minimum"] == 0 and side["object"]["Maximum"] == 4
    assert "Columns" not in side


def test_touch_forces_round_trip_and_old_files_read_as_na(tmp_path):
    path = tmp_path / "run-a_task-fabric4afc_events.tsv"
    pressed = touch("a", "a", 1, 0.0, 2.5, 1, "robot", force_n=4.25, peak_force_n=5.5,
                    force_threshold_n=5.0, depth_mm=-0.125)
    write_table(path, [pressed, touch("a", "a", 1, 2.5, 2.0, 2, "robot")], TOUCHES)
    assert path.read_text().splitlines()[1].endswith("robot\t4.25\t5.5\t5.0\t-0.125")
    back = records_from_frame(read_table(path), TOUCHES)
    assert back[0] == pressed and back[1].force_n is None and back[1].depth_mm is None
    # a file from before the force columns: every touch reads with n/a forces
    old = write_touches(tmp_path, "01\t01\t1\t0.0\t1.5\t0\tlive\n01\t01\t1\t1.5\t1\t3\tvideo\n")
    frame = read_table(old)
    assert list(frame.columns) == TOUCHES.column_names
    assert frame[["force_n", "peak_force_n", "force_threshold_n", "depth_mm"]].isna().all().all()
    assert frame["duration"].tolist() == [1.5, 1.0]
    # some of the new columns but not all is not an old file: the order is checked
    partial = HEADER_TOUCHES.replace("\n", "\tpeak_force_n\tforce_n\n")
    bad = write_touches(tmp_path, "01\t01\t1\t0\t1\t1\trobot\t1\t1\n", partial)
    with pytest.raises(RecordError, match="columns must be in the order"):
        read_table(bad)
    # a bad force is located like any other cell
    bad = write_touches(tmp_path, "01\t01\t1\t0\t1\t1\trobot\tlots\tn/a\tn/a\tn/a\n",
                        HEADER_TOUCHES_NOW)
    with pytest.raises(RecordError, match=r"row 2: column 'force_n': 'lots' is not a finite"):
        read_table(bad)


def test_missing_values_are_written_as_na(tmp_path):
    path = tmp_path / "x_beh.tsv"
    write_table(path, [human_trial(response=None, correct=0, response_time=None)], TRIALS)
    row = path.read_text().splitlines()[1].split("\t")
    assert row[2] == row[3] == row[13] == row[16] == "n/a"


def test_sidecar_carries_provenance(tmp_path):
    path = tmp_path / "x_design.tsv"
    row = DesignRow("01", 1, 1, "A", "A", "B", "C", "D", 1)
    write_table(path, [row], DESIGN, {"seed": 11, "protocol": "p.yaml"}, {"Balance": {"x": 1}})
    side = read_sidecar(path)
    assert side["Provenance"]["seed"] == 11
    assert side["Provenance"]["protocol"] == "p.yaml"
    assert side["Balance"] == {"x": 1}


def write_touches(tmp_path, body: str, header: str = HEADER_TOUCHES):
    path = tmp_path / "sub-01_ses-01_task-fabric4afc_events.tsv"
    path.write_text(header + body, encoding="utf-8")
    return path


NUMBER_0_4 = "is not a whole number in [0, 4]"


@pytest.mark.parametrize(
    ("row", "expected"),
    [
        ("01\t01\t1\t0.0\t-1\t0\tlive\n",
         "row 2: column 'duration': '-1' is not a finite number >= 0"),
        ("01\t01\t1\t0.0\t1\t5\tlive\n", f"row 2: column 'object': '5' {NUMBER_0_4}"),
        ("01\t01\t1\t0.0\t1\tx\tlive\n", "row 2: column 'object': 'x' is not a whole number"),
        ("01\t01\t1\t0.0\t1\t1\tvid\n",
         "row 2: column 'source': 'vid' is not one of live, video, robot"),
        ("01\t01\t0\t0.0\t1\t1\tlive\n", "row 2: column 'trial': '0' is not a whole number >= 1"),
        ("01\t01\t1\tnan\t1\t1\tlive\n", "row 2: column 'onset': 'nan' is not a finite number"),
        ("s-1\t01\t1\t0\t1\t1\tlive\n", "row 2: column 'agent': 's-1' is not a label"),
        ("01\t01\t1\t\t1\t1\tlive\n", "row 2: column 'onset': an empty cell (write n/a"),
        ("01\t01\t1\tn/a\t1\t1\tlive\n", "row 2: column 'onset': n/a, but a value is required"),
    ],
)
def test_bad_cells_are_located(tmp_path, row, expected):
    path = write_touches(tmp_path, row)
    with pytest.raises(RecordError) as err:
        read_table(path)
    assert str(err.value).startswith(f"{path}: {expected}")
    assert len(err.value.faults) == 1


def test_faults_are_reported_in_row_order_one_line_each(tmp_path):
    good = "01\t01\t1\t0.0\t1.0\t1\tlive\n"
    path = write_touches(tmp_path, good + "01\t01\t1\t0.0\t1.0\t9\tlive\n" + good
                         + "01\t01\t1\t0.0\t-2\t1\tbad\n")
    with pytest.raises(RecordError) as err:
        read_table(path)
    lines = str(err.value).splitlines()
    assert [line.split(": ")[1:3] for line in lines] == [
        ["row 3", "column 'object'"], ["row 5", "column 'duration'"], ["row 5", "column 'source'"]]


def test_many_faults_are_capped_with_a_count(tmp_path):
    path = write_touches(tmp_path, "01\t01\t1\t0.0\t1.0\t9\tlive\n" * 25)
    with pytest.raises(RecordError) as err:
        read_table(path)
    assert len(err.value.faults) == 10
    assert str(err.value).endswith("... and 15 more faults")


def test_missing_and_unknown_columns_are_named(tmp_path):
    header = "agent\tsession\ttrial\tonset\tduration\tobj\tsource\n"
    path = write_touches(tmp_path, "01\t01\t1\t0\t1\t1\tlive\n", header)
    with pytest.raises(RecordError) as err:
        read_table(path)
    message = str(err.value)
    assert "row 1: missing column(s) object" in message
    assert "unknown column(s) obj" in message


def test_ragged_row_is_located(tmp_path):
    path = write_touches(tmp_path, "01\t01\t1\t0\t1\tlive\n")
    with pytest.raises(RecordError, match=r"row 2: 6 cells, but the header has 7 columns"):
        read_table(path)


def test_not_utf8_is_reported(tmp_path):
    path = tmp_path / "x_events.tsv"
    path.write_bytes(HEADER_TOUCHES.encode() + b"\xff\xfe\n")
    with pytest.raises(RecordError, match="not UTF-8"):
        read_table(path)


def test_cross_column_rules(tmp_path):
    path = tmp_path / "x_beh.tsv"
    write_table(path, [human_trial()], TRIALS)
    text = path.read_text()
    # response 3 while correct says 1: correct must equal (response == match_position)
    bad = text.replace("\t2\t2\t1\t7\t", "\t2\t3\t1\t7\t")
    path.write_text(bad)
    with pytest.raises(RecordError, match=r"row 2: column 'correct': does not equal"):
        read_table(path)
    # a human with a strategy
    path.write_text(text.replace("human\tn/a", "human\tvariance"))
    with pytest.raises(RecordError,
                       match=r"column 'strategy': must be n/a for a \(simulated\) participant"):
        read_table(path)


def test_match_position_must_hold_the_reference(tmp_path):
    path = tmp_path / "x_design.tsv"
    path.write_text("\t".join(DESIGN.column_names) + "\n01\t1\t1\tA\tB\tA\tC\tD\t1\n")
    with pytest.raises(RecordError, match=r"column 'match_position': the comparison at "):
        read_table(path)


def test_duplicate_keys_are_rejected(tmp_path):
    path = tmp_path / "x_design.tsv"
    row = "01\t1\t1\tA\tA\tB\tC\tD\t1\n"
    path.write_text("\t".join(DESIGN.column_names) + "\n" + row + row)
    with pytest.raises(RecordError, match=r"row 3: column 'trial': duplicate row for "
                                          r"participant=01, trial=1"):
        read_table(path)


def test_rounds_probabilities_must_sum_to_one(tmp_path):
    path = tmp_path / "x_rounds.tsv"
    cells = ["r1", "1", "0", "5", "n/a", "1", "0.5", "0.5", "0.5", "0.0",
             "0.1", "0.1", "0.1", "0.1", "1.0", "1", "0.42"]  # the last: compute_s
    path.write_text("\t".join(ROUNDS.column_names) + "\n" + "\t".join(cells) + "\n")
    with pytest.raises(RecordError, match=r"p_1..p_4 must sum to 1"):
        read_table(path)


def test_writer_refuses_invalid_records_and_leaves_no_file(tmp_path):
    path = tmp_path / "x_events.tsv"
    with pytest.raises(RecordError, match="column 'object'"):
        write_table(path, [touch("01", "01", 1, 0.0, 1.0, 7, "live")], TOUCHES)
    assert list(tmp_path.iterdir()) == []


def test_schema_is_chosen_from_the_name():
    assert schema_for_path("sub-01_ses-01_task-fabric4afc_beh.tsv") is TRIALS
    assert schema_for_path("touches.tsv") is TOUCHES
    with pytest.raises(RecordError, match="cannot tell the record type"):
        schema_for_path("notes.tsv")


UNITS = {"onset": "s", "duration": "s", "response_time": "s", "compute_s": "s",
         "force_n": "N", "peak_force_n": "N", "force_threshold_n": "N", "depth_mm": "mm"}
"""Every column with a unit, by hand from docs/architecture.md (SI symbols, as BIDS asks)."""


@pytest.mark.parametrize("schema", [*SCHEMAS.values(), PARTICIPANTS, CLASSIFY],
                         ids=lambda s: s.name)
def test_every_column_is_described_from_the_schema(schema):
    # the sidecar's data dictionary is made from the schema, so the two cannot drift:
    # every column an entry, a unit where it has one, its levels where it is categorical
    entries = {c.name: c.sidecar() for c in schema.columns}
    assert list(entries) == schema.column_names
    for name, entry in entries.items():
        assert entry["Description"].strip(), name
        assert entry.get("Units") == UNITS.get(name), name
        column = schema.column(name)
        if column.kind == "enum":
            assert list(entry["Levels"]) == list(column.levels) and all(
                entry["Levels"].values()), name
        if "Levels" in entry and column.kind == "int":  # codes such as object 0-4
            assert [int(k) for k in entry["Levels"]] == list(
                range(int(column.minimum), int(column.maximum) + 1)), name


def test_a_sidecar_holds_its_dictionary_at_the_top_level_and_its_own_keys(tmp_path):
    path = tmp_path / "sub-01_ses-01_task-fabric4afc_beh.tsv"
    write_table(path, [human_trial()], TRIALS, {"seed": 3}, {"Screening": {"passed": True}})
    side = read_sidecar(path)
    assert side["TaskName"] == "fabric4afc"  # the BIDS task, for the validator's summary
    assert [k for k in side if k in TRIALS.column_names] == TRIALS.column_names
    assert side["agent_kind"]["Levels"]["simulated"].startswith("a model-made participant")
    assert sidecar_extras(side, TRIALS) == {"Screening": {"passed": True}}
    # a sidecar of an earlier version: its dictionary under Columns, which is not kept
    assert sidecar_extras({"Provenance": {}, "Columns": {"agent": {}}, "Responses": []},
                          TRIALS) == {"Responses": []}
    with pytest.raises(ValueError, match="would hide a column's description"):
        write_table(path, [human_trial()], TRIALS, None, {"agent": {"Description": "x"}})
    with pytest.raises(ValueError, match="events sidecar must hold an object"):
        write_table(tmp_path / "x_events.tsv", [touch("a", "a", 1, 0.0, 1.0, 1, "robot")],
                    TOUCHES, None, {"configuration": "DA"})


def test_touches_in_the_old_column_order_read_as_in_the_new(tmp_path):
    rows = [touch("01", "01", 1, 0.0, 1.5, 0, "live"),
            touch("01", "01", 2, 0.25, 2.0, 3, "video")]
    new = tmp_path / "new_events.tsv"
    write_table(new, rows, TOUCHES)
    assert new.read_text().splitlines()[1] == "0.0\t1.5\t01\t01\t1\t0\tlive\tn/a\tn/a\tn/a\tn/a"
    old = tmp_path / "old" / "sub-01_ses-01_task-fabric4afc_events.tsv"
    old.parent.mkdir()
    old.write_text(HEADER_TOUCHES + "01\t01\t1\t0.0\t1.5\t0\tlive\n"
                   "01\t01\t2\t0.25\t2.0\t3\tvideo\n")
    pd.testing.assert_frame_equal(read_table(old), read_table(new))
    assert records_from_frame(read_table(old), TOUCHES) == rows
    # an order no version wrote is refused, naming the order to write
    odd = HEADER_TOUCHES_NOW.replace("onset\tduration", "duration\tonset")
    bad = write_touches(tmp_path, "1.5\t0.0\t01\t01\t1\t0\tlive\tn/a\tn/a\tn/a\tn/a\n", odd)
    with pytest.raises(RecordError, match="columns must be in the order onset, duration, agent"):
        read_table(bad)
