"""Every BORIS 7-9 export layout, one hand-written fixture file each (TSV, CSV, XLSX).

The fixtures in ``fixtures/coding/`` copy the layouts BORIS's own export
code writes (read tag by tag in the BORIS repository: ``export_observation.py``,
``export_events.py``, ``core.py``; and its ``tests/files/``), with our own
events: the tabular export of BORIS 7-8.9 with its metadata preamble and the
``Status`` column, the tabular export of 8.9.4 onwards (``Behavior type``, an
empty ``Subject`` cell for no focal subject), and the aggregated exports of
7.x, 8.0-8.9 (one ``Modifiers`` column) and 8.9.4 onwards (``Modifier #n``).
The XLSX files are made here from the TSV fixtures, cell for cell, with
openpyxl (BORIS's tablib writes times as text and a few columns as numbers).

The session (see ``make_session``) has trial 1 at session time 10-20 s and
trial 2 at 30-40 s; the video runs 5 s ahead (trial 1 = video 15-25 s, trial
2 = video 35-45 s). A touch's onset is its video start minus its trial's
start in video time; its duration is stop minus start. Each expected value
below is worked out by hand in the comment above it.
"""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

import pytest

from protocols import read_sidecar
from study.coding import import_video_coding, load_mapping
from tart.cli import main
from tests.study.test_coding_import import EXPECTED, make_session, video_rows

FIXTURES = Path(__file__).parent / "fixtures" / "coding"
OBJECTS = "objects: {ref: 0, c1: 1, c2: 2, c3: 3, c4: 4}\n"


@pytest.fixture
def session(tmp_path):
    return make_session(tmp_path)


def mapping(tmp: Path, extra: str = "trial: trial\n", name: str = "m.yaml"):
    path = tmp / name
    path.write_text("kind: video-coding\n" + OBJECTS + extra)
    return load_mapping(path)


def fixture(tmp: Path, name: str) -> Path:
    return Path(shutil.copy(FIXTURES / name, tmp / name))


def to_xlsx(tsv: Path, out: Path, numbers: tuple[str, ...] = (), sheet: str = "sub01") -> Path:
    """The TSV fixture's cells in a workbook; cells of the ``numbers`` columns written as numbers.

    In the preamble (rows above the header) the value of ``Time offset (s)`` is a
    number, as in BORIS's own XLSX test export.
    """
    import openpyxl

    rows = list(csv.reader(tsv.open(newline="", encoding="utf-8"), delimiter="\t"))
    header_at = next(i for i, r in enumerate(rows) if "Behavior" in r)
    numeric = {rows[header_at].index(n) for n in numbers}
    wb = openpyxl.Workbook()
    ws = wb.active
    ws.title = sheet
    for i, row in enumerate(rows):
        for j, cell in enumerate(row):
            value: object = cell
            if cell == "":
                continue  # tablib leaves an empty cell empty
            if (i > header_at and j in numeric) or (i < header_at and row[0] == "Time offset (s)"
                                                     and j == 1):
                value = float(cell)
            ws.cell(row=i + 1, column=j + 1, value=value)
    wb.save(out)
    return out


# --- tabular, BORIS 7.0-8.9: preamble, then Time ... Status -------------------------------------

# boris7_tabular.tsv: 17 preamble rows (observation id, media, date, description, time offset,
# two independent variables), header in row 18; no focal subject (empty Subject cells).
# trial markers 15.000-25.000 and 35.000-45.000; 'comment' is a POINT (ignored).
# trial 1: ref 15.400-16.900 -> onset 15.4-15 = 0.4, duration 16.9-15.4 = 1.5
#          c2  17.200-19.950 -> onset 2.2, duration 2.75
# trial 2: c4  35.750-38.000 -> onset 35.75-35 = 0.75, duration 2.25
#          ref 38.500-40.125 -> onset 3.5, duration 1.625
BORIS7_TABULAR = [(1, 0.4, 1.5, 0), (1, 2.2, 2.75, 2), (2, 0.75, 2.25, 4), (2, 3.5, 1.625, 0)]


def test_boris7_tabular_tsv_with_preamble_and_status(session):
    tmp, data, paths = session
    src = fixture(tmp, "boris7_tabular.tsv")
    result = import_video_coding(src, data, "01", "01",
                                 mapping(tmp, "trial: trial\nignore: [comment]\n"))
    assert result.layout == "BORIS tabular events, 7.0-8.9 (preamble, Status)"
    assert video_rows(paths) == BORIS7_TABULAR
    assert read_sidecar(paths["trials"])["VideoCoding"]["layout"] == result.layout


def test_boris7_tabular_xlsx(session):
    # the same cells in a workbook: times as text ('15.400', as tablib writes them), FPS and the
    # preamble's time offset as numbers -> the same touches as the TSV
    tmp, data, paths = session
    src = to_xlsx(FIXTURES / "boris7_tabular.tsv", tmp / "boris7_tabular.xlsx", numbers=("FPS",))
    result = import_video_coding(src, data, "01", "01",
                                 mapping(tmp, "trial: trial\nignore: [comment]\n"))
    assert result.layout == "BORIS tabular events, 7.0-8.9 (preamble, Status)"
    assert video_rows(paths) == BORIS7_TABULAR


def test_boris7_tabular_xlsx_resaved_with_numeric_times(session):
    # a workbook saved again by Excel holds the times as numbers: 15.4 reads as 15.4
    tmp, data, paths = session
    src = to_xlsx(FIXTURES / "boris7_tabular.tsv", tmp / "resaved.xlsx",
                  numbers=("Time", "FPS", "Total length"))
    import_video_coding(src, data, "01", "01", mapping(tmp, "trial: trial\nignore: [comment]\n"))
    assert video_rows(paths) == BORIS7_TABULAR


# boris8_tabular.csv: BORIS 8.x, CSV, preamble of 13 rows, header in row 14 with a 'Modifier 1'
# column (pressure: light / firm, part of BORIS's pairing key); subject P01, and an
# 'Experimenter' subject whose c3 16.000-18.000 overlaps P01's touches unless left out.
# Touches of P01 (EXPECTED of test_coding_import.py):
# trial 1 (15-25): ref 15.5-17.0 -> 0.5, 1.5; c1 17.0-19.5 -> 2.0, 2.5; c2 20.0-24.0 -> 5.0, 4.0
# trial 2 (35-45): c3 36.0-38.0 -> 1.0, 2.0; ref 38.5-39.0 -> 3.5, 0.5
def test_boris8_tabular_csv_with_a_modifier_column_and_two_subjects(session):
    tmp, data, paths = session
    src = fixture(tmp, "boris8_tabular.csv")
    result = import_video_coding(src, data, "01", "01",
                                 mapping(tmp, "trial: trial\nsubject: P01\n"))
    assert result.layout == "BORIS tabular events, 7.0-8.9 (preamble, Status)"
    assert video_rows(paths) == EXPECTED


def test_boris8_tabular_csv_needs_the_subject_named(session, capsys):
    tmp, data, _ = session
    src = fixture(tmp, "boris8_tabular.csv")
    mapping(tmp)
    assert main(["coding", "import", str(src), "--data", str(data), "-p", "01",
                 "--mapping", str(tmp / "m.yaml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"tart: error: {src}: events of several subjects (Experimenter, P01); name the "
                   "one to import with 'subject:' in the mapping file"]


# --- tabular, BORIS 8.9.4 onwards: no preamble, Behavior type START/STOP/POINT -------------------

# boris9_tabular.tsv: the header of BORIS 9.12's export (with 'Time offset (s)' and
# 'Modifier #1'); objects are the modifier of the behaviour 'touch'; no focal subject is an
# EMPTY Subject cell; an 'Experimenter' subject also codes a 'trial' state (26-27 s), which
# would be a third trial marker unless subject: No focal subject leaves it out.
# trial 1 (15-25): touch|c3 15.200-16.000 -> onset 0.2, duration 0.8
#                  touch|ref 16.000-18.250 -> onset 1.0, duration 2.25
#                  touch|c3 18.400-21.000 -> onset 3.4, duration 2.6
# trial 2 (35-45): touch|c2 35.500-37.000 -> onset 0.5, duration 1.5
#                  touch|c1 37.500-40.250 -> onset 2.5, duration 2.75
BORIS9_TABULAR = [(1, 0.2, 0.8, 3), (1, 1.0, 2.25, 0), (1, 3.4, 2.6, 3), (2, 0.5, 1.5, 2),
                  (2, 2.5, 2.75, 1)]
MODIFIER_MAPPING = "trial: trial\nmodifier: {behavior: touch}\nsubject: No focal subject\n"


@pytest.mark.parametrize("subject", ["No focal subject", '""'])
def test_boris9_tabular_tsv_empty_subject_is_no_focal_subject(session, subject):
    tmp, data, paths = session
    src = fixture(tmp, "boris9_tabular.tsv")
    extra = f"trial: trial\nmodifier: {{behavior: touch}}\nsubject: {subject}\n"
    result = import_video_coding(src, data, "01", "01", mapping(tmp, extra))
    assert result.layout == "BORIS tabular events, 8.9.4 or later (Behavior type)"
    assert video_rows(paths) == BORIS9_TABULAR


def test_boris9_tabular_xlsx(session):
    # BORIS 9.12's XLSX: times and FPS as text, 'Observation duration' and 'Time offset (s)'
    # as numbers -> the same touches as the TSV
    tmp, data, paths = session
    src = to_xlsx(FIXTURES / "boris9_tabular.tsv", tmp / "boris9_tabular.xlsx",
                  numbers=("Observation duration", "Time offset (s)"))
    import_video_coding(src, data, "01", "01", mapping(tmp, MODIFIER_MAPPING))
    assert video_rows(paths) == BORIS9_TABULAR


def test_boris9_touch_without_its_modifier_is_located(session):
    tmp, data, _ = session
    src = tmp / "nomod.tsv"
    text = (FIXTURES / "boris9_tabular.tsv").read_text()
    src.write_text(text.replace("\ttouch\t\tc2\t", "\ttouch\t\t\t"))  # rows 13-14 lose 'c2'
    with pytest.raises(Exception, match=r"nomod.tsv: rows 13-14: 'touch' at 35.500-37.000 s has "
                                        r"no modifier #1"):
        import_video_coding(src, data, "01", "01", mapping(tmp, MODIFIER_MAPPING))


# boris811_tabular.csv: BORIS 8.11 (before 'Time offset (s)' joined the header), CSV, one
# independent variable column ('room'); plain behaviour codes; 'noise' is a POINT (ignored).
# trial 1 (15-25): c4 15.000-16.500 -> onset 0.0, duration 1.5; ref 17.000-20.125 -> 2.0, 3.125
# trial 2 (35-45): c1 36.250-37.000 -> onset 1.25, duration 0.75; c2 37.000-44.000 -> 2.0, 7.0
def test_boris811_tabular_csv(session):
    tmp, data, paths = session
    src = fixture(tmp, "boris811_tabular.csv")
    result = import_video_coding(src, data, "01", "01",
                                 mapping(tmp, "trial: trial\nignore: [noise]\n"))
    assert result.layout == "BORIS tabular events, 8.9.4 or later (Behavior type)"
    assert video_rows(paths) == [(1, 0.0, 1.5, 4), (1, 2.0, 3.125, 0), (2, 1.25, 0.75, 1),
                                 (2, 2.0, 7.0, 2)]


# --- aggregated ---------------------------------------------------------------------------------

# boris7_aggregated.tsv: BORIS 7 (Media file, Total length, FPS, an independent variable, one
# Modifiers column); no trial markers, so trials are cut by the session log with --offset 5:
# trial 1 = session 10-20 = video 15-25, trial 2 = video 35-45. 'comment' is a POINT
# (Start = Stop = 19.000, Duration NA), ignored.
# trial 1: ref 15.300-16.800 -> onset 0.3, duration 1.5; c1 17.100-18.000 -> 2.1, 0.9;
#          c4 18.000-22.500 -> 3.0, 4.5
# trial 2: c2 36.200-37.000 -> onset 1.2, duration 0.8; ref 37.250-39.900 -> 2.25, 2.65
def test_boris7_aggregated_tsv_cut_by_the_session_log(session, capsys):
    tmp, data, paths = session
    src = fixture(tmp, "boris7_aggregated.tsv")
    mapping(tmp, "ignore: [comment]\n")
    assert main(["coding", "import", str(src), "--data", str(data), "-p", "01",
                 "--mapping", str(tmp / "m.yaml"), "--offset", "5"]) == 0
    out = capsys.readouterr().out
    assert "BORIS aggregated events, 7.x (Media file, Modifiers), trials cut by log" in out
    assert video_rows(paths) == [(1, 0.3, 1.5, 0), (1, 2.1, 0.9, 1), (1, 3.0, 4.5, 4),
                                 (2, 1.2, 0.8, 2), (2, 2.25, 2.65, 0)]


# boris8_aggregated.csv: BORIS 8.0-8.9 (Observation type, Source, Total length, image columns,
# one Modifiers column); objects are modifier set 1 of 'touch', a second set (firm / light)
# joined with '|': 'c2|firm'.
# trial 1 (15-25): c2 15.100-17.600 -> onset 0.1, duration 2.5; ref 18.000-19.000 -> 3.0, 1.0;
#                  c2 19.250-24.800 -> onset 4.25, duration 5.55
# trial 2 (35-45): c4 35.500-36.000 -> onset 0.5, duration 0.5; ref 36.000-41.500 -> 1.0, 5.5
def test_boris8_aggregated_csv_objects_as_joined_modifiers(session):
    tmp, data, paths = session
    src = fixture(tmp, "boris8_aggregated.csv")
    extra = "trial: trial\nmodifier: {behavior: touch, set: 1}\n"
    result = import_video_coding(src, data, "01", "01", mapping(tmp, extra))
    assert result.layout == "BORIS aggregated events, 8.0-8.9 (Source, Modifiers)"
    assert video_rows(paths) == [(1, 0.1, 2.5, 2), (1, 3.0, 1.0, 0), (1, 4.25, 5.55, 2),
                                 (2, 0.5, 0.5, 4), (2, 1.0, 5.5, 0)]


# boris9_aggregated.tsv: BORIS 9 (Time offset (s), Coding duration, Media duration (s),
# FPS (frame/s), Modifier #1, Media file name ...), two observations grouped in one file;
# 'No focal subject' written out. Observation sub01_ses01:
# trial 1 (15-25): touch|ref 15.800-17.300 -> onset 0.8, duration 1.5
#                  touch|c1 17.300-18.050 -> onset 2.3, duration 0.75
#                  touch|c4 19.000-24.500 -> onset 4.0, duration 5.5
# trial 2 (35-45): touch|c3 35.250-39.000 -> onset 0.25, duration 3.75
#                  touch|ref 40.000-44.999 -> onset 5.0, duration 4.999
BORIS9_AGGREGATED = [(1, 0.8, 1.5, 0), (1, 2.3, 0.75, 1), (1, 4.0, 5.5, 4), (2, 0.25, 3.75, 3),
                     (2, 5.0, 4.999, 0)]


def test_boris9_aggregated_tsv_one_observation_of_two(session):
    # the same mapping as the tabular 9 file: 'subject: No focal subject' selects the written-out
    # name here and the empty cells there
    tmp, data, paths = session
    src = fixture(tmp, "boris9_aggregated.tsv")
    result = import_video_coding(src, data, "01", "01",
                                 mapping(tmp, MODIFIER_MAPPING + "observation: sub01_ses01\n"))
    assert result.layout == "BORIS aggregated events, 8.9.4 or later (Modifier #n)"
    assert video_rows(paths) == BORIS9_AGGREGATED


def test_boris9_aggregated_xlsx(session):
    tmp, data, paths = session
    src = to_xlsx(FIXTURES / "boris9_aggregated.tsv", tmp / "boris9_aggregated.xlsx",
                  numbers=("Time offset (s)",), sheet="Aggregated events")
    import_video_coding(src, data, "01", "01",
                        mapping(tmp, MODIFIER_MAPPING + "observation: sub01_ses01\n"))
    assert video_rows(paths) == BORIS9_AGGREGATED


def test_boris9_aggregated_two_observations_need_a_choice(session):
    tmp, data, _ = session
    src = fixture(tmp, "boris9_aggregated.tsv")
    with pytest.raises(Exception, match=r"events of several observations \(sub01_ses01, "
                                        r"sub02_ses01\); name the one to import with "
                                        r"'observation:'"):
        import_video_coding(src, data, "01", "01", mapping(tmp, MODIFIER_MAPPING))


def test_a_workbook_with_events_on_two_sheets_is_refused(session):
    import openpyxl

    tmp, data, _ = session
    one = to_xlsx(FIXTURES / "boris9_tabular.tsv", tmp / "one.xlsx")
    wb = openpyxl.load_workbook(one)
    wb.copy_worksheet(wb.active).title = "copy"
    wb.save(tmp / "two.xlsx")
    with pytest.raises(Exception, match=r"events on several sheets \('sub01', 'copy'\)"):
        import_video_coding(tmp / "two.xlsx", data, "01", "01", mapping(tmp, MODIFIER_MAPPING))


def test_boris_numbered_trial_markers_by_their_modifier(session):
    # the trial state's modifier is the trial number: '2' on the marker at 15-25 s, '1' on the
    # one at 35-45 s, so trial 1 is the second window: the touches of BORIS9_AGGREGATED with
    # their trials swapped (onsets from their own marker's start, as before)
    tmp, data, paths = session
    text = (FIXTURES / "boris9_aggregated.tsv").read_text()
    for start, number in (("15.000", "2"), ("35.000", "1")):
        text = text.replace(f"\ttrial\tNot defined\t\tSTATE\t{start}",
                            f"\ttrial\tNot defined\t{number}\tSTATE\t{start}", 1)
    src = tmp / "numbered.tsv"
    src.write_text(text)
    extra = ("trial: {code: trial, numbered: true}\nmodifier: {behavior: touch}\n"
             "subject: No focal subject\nobservation: sub01_ses01\n")
    import_video_coding(src, data, "01", "01", mapping(tmp, extra))
    assert video_rows(paths) == [(1, 0.25, 3.75, 3), (1, 5.0, 4.999, 0),
                                 (2, 0.8, 1.5, 0), (2, 2.3, 0.75, 1), (2, 4.0, 5.5, 4)]
