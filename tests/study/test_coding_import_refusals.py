"""What `tart coding import` refuses: one line, exit 2, the data folder byte for byte as before.

Files that are not exports of events (a BORIS project, BORIS's HTML table,
spreadsheets and dumps this import does not read), tables that are no
export at all, a session without a session log (a simulated participant)
when no trial markers are given, and ELAN tiers ELAN cannot time either.
A long list of faults stops at 20 located lines and "… and N more". A
simulated participant's session does take a video coding with trial markers.
"""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

import pytest

from protocols import read_table
from study.design_files import write_study_design
from study.simulate import simulate_participants
from tart.cli import main
from tests.study.test_coding_import import MARKERS, boris_new, eaf, make_session

FIXTURES = Path(__file__).parent / "fixtures" / "coding"
EXPORT_HINT = ("in BORIS open the project and use Observations > Export events > Tabular events "
               "(or Aggregated events), saved as TSV, CSV or XLSX")


def tree_hash(root: Path) -> str:
    """One digest of every file's path and bytes under ``root``."""
    h = hashlib.sha256()
    for path in sorted(p for p in root.rglob("*") if p.is_file()):
        h.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def refused(capsys, source: Path, data: Path, participant: str = "01", *more: str) -> list[str]:
    """Run the import; assert exit 2 and an untouched data folder; return stderr's lines."""
    before = tree_hash(data)
    status = main(["coding", "import", str(source), "--data", str(data), "-p", participant,
                   *more])
    captured = capsys.readouterr()
    assert status == 2
    assert "Traceback" not in captured.err
    assert tree_hash(data) == before
    return captured.err.strip().splitlines()


@pytest.fixture
def session(tmp_path):
    return make_session(tmp_path)


NOT_EXPORTS = {
    # file name -> (its bytes, or None for the fixture of that name; what the line must say)
    "project.boris": (None, "a BORIS project file (the whole project as JSON), not an export of "
                            "events"),
    "tabular.html": (None, "an HTML table (BORIS's HTML export is for reading, not for import), "
                           "not an export of events"),
    "events.json": (b'{"observations": {}, "behaviors_conf": {}}',
                    "a BORIS project file (the whole project as JSON)"),
    "events.ods": (b"PK\x03\x04" + b"\0" * 100, "an OpenDocument spreadsheet (.ods)"),  # a zip
    "events.xls": (b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1" + b"\0" * 100,
                   "an Excel 97-2003 workbook (.xls)"),
    "events.pkl": (b"\x80\x04\x95", "BORIS's pandas export (a Python pickle), which is never "
                                    "read: unpickling runs code"),
    "project.boris.gz": (b"\x1f\x8b\x08\x00", "a BORIS project file"),
    "events.rds": (b"X\n", "BORIS's R data frame export (.rds)"),
    "events.sql": (b"BEGIN TRANSACTION;", "BORIS's SQL dump of aggregated events"),
    "events.sds": (b"% SDIS file created by BORIS", "BORIS's SDIS export"),
    "events.tbs": (b"# obs1", "BORIS's timed behavioural sequences"),
}


@pytest.mark.parametrize("name", sorted(NOT_EXPORTS))
def test_files_that_are_not_exports_are_refused_in_one_line(session, capsys, name):
    tmp, data, _ = session
    content, what = NOT_EXPORTS[name]
    src = tmp / name
    if content is None:
        shutil.copy(FIXTURES / name, src)
    else:
        src.write_bytes(content)
    err = refused(capsys, src, data, "01", "--mapping", str(tmp / "map.yaml"))
    assert len(err) == 1
    assert err[0].startswith(f"tart: error: {src}: ")
    assert what in err[0]
    assert err[0].endswith(EXPORT_HINT)


def test_a_broken_workbook_is_one_line(session, capsys):
    tmp, data, _ = session
    src = tmp / "events.xlsx"
    src.write_bytes(b"PK\x03\x04 not a zip archive")
    err = refused(capsys, src, data, "01", "--mapping", str(tmp / "map.yaml"))
    assert len(err) == 1 and err[0].startswith(f"tart: error: {src}: not a readable XLSX workbook")


def test_text_that_is_not_utf8_is_one_line(session, capsys):
    tmp, data, _ = session
    src = tmp / "latin1.tsv"
    # 'Subject\tBehavior\n' is bytes 0-16, 'P' byte 17, the Latin-1 'é' byte 18
    src.write_bytes("Subject\tBehavior\nP\xe9\tref\n".encode("latin-1"))
    err = refused(capsys, src, data, "01", "--mapping", str(tmp / "map.yaml"))
    assert err == [f"tart: error: {src}: not UTF-8 text (byte 18); BORIS writes TSV and CSV as "
                   "UTF-8: export again, or save a spreadsheet as XLSX"]


def test_a_table_that_is_no_export_says_what_a_boris_header_is(session, capsys):
    tmp, data, _ = session
    src = tmp / "notes.csv"
    src.write_text("when,what\n15.0,reference\n")
    err = refused(capsys, src, data, "01", "--mapping", str(tmp / "map.yaml"))
    assert err == [f"tart: error: {src}: not a BORIS events export: no row (of the first 500) "
                   "has the columns Subject, Behavior and either Time with Status or Behavior "
                   "type (tabular events) or Behavior type, Start (s) and Stop (s) (aggregated "
                   "events) (the first row holds: when, what)"]


def test_an_elan_tier_elan_cannot_time_is_refused_in_one_line(session, capsys):
    tmp, data, _ = session
    src = tmp / "unaligned.eaf"
    text = (FIXTURES / "elan_included.eaf").read_text()
    src.write_text(text.replace('TIME_SLOT_ID="ts8" TIME_VALUE="36000"', 'TIME_SLOT_ID="ts8"'))
    (tmp / "elan.yaml").write_text("kind: video-coding\nobjects: {ref: 0, c2: 2, c4: 4}\n"
                                   "trial: {tier: trial}\ntiers: [object]\n")
    err = refused(capsys, src, data, "01", "--mapping", str(tmp / "elan.yaml"))
    assert len(err) == 1
    assert err[0].startswith(f"tart: error: {src}: tier 'object' refused: its parent tier "
                             "'contact' cannot be timed")


def test_a_long_fault_list_stops_at_20_lines(session, capsys):
    # two tiers coding the same 30 touches: each touch of the second overlaps one of the first:
    # 30 faults -> 20 lines and "… and 10 more"
    tmp, data, _ = session
    touches = [(15000 + 300 * i, 15000 + 300 * i + 200, "ref") for i in range(30)]
    src = tmp / "twice.eaf"
    src.write_text(eaf({"touch": touches, "again": touches,
                        "trial": [(int(s * 1000), int(e * 1000), c) for c, s, e in MARKERS]}))
    err = refused(capsys, src, data, "01", "--mapping", str(tmp / "map.yaml"))
    assert len(err) == 21
    assert all(" overlaps 'ref' at " in line for line in err[:20])
    assert err[20] == "tart: error: … and 10 more"


# --- a session without a session log: a simulated participant ----------------------------------

@pytest.fixture
def simulated(tmp_path):
    """A simulated participant (sim01) with a two-trial session: trials and touches, no log."""
    write_study_design(["A", "B", "C", "D", "E"], 2, 1, tmp_path / "design")
    data = tmp_path / "data"
    simulate_participants(tmp_path / "design", 1, 7, data, trials=2)
    beh = data / "sub-sim01" / "ses-01" / "beh"
    assert not (beh / "sub-sim01_ses-01_task-fabric4afc_log.jsonl").exists()
    return tmp_path, data, beh


def test_a_session_without_a_log_says_what_to_give_instead(simulated, capsys):
    tmp, data, beh = simulated
    src = tmp / "coded.tsv"
    src.write_text(boris_new([("ref", 15.5, 17.0), ("c1", 36.0, 37.0)]))
    (tmp / "nomarker.yaml").write_text("kind: video-coding\nobjects: {ref: 0, c1: 1}\n")
    err = refused(capsys, src, data, "sim01", "--mapping", str(tmp / "nomarker.yaml"))
    assert err == [f"tart: error: {beh / 'sub-sim01_ses-01_task-fabric4afc_log.jsonl'}: no "
                   "session log, so trials cannot be cut by the log (this session was not run "
                   "with 'tart session', e.g. a simulated participant); mark each trial in the "
                   "coding file (a state spanning the trial, named with 'trial:' in the mapping "
                   "file; in ELAN also a tier of trials) or give the touches as a plain table "
                   "timed from each trial's start (trial, object, start, stop)"]


def test_a_simulated_session_takes_a_video_coding_with_trial_markers(simulated, capsys):
    # markers 15-25 and 35-45 -> trial 1: ref 15.5-17.0 -> onset 0.5, duration 1.5;
    # c1 17.0-19.5 -> 2.0, 2.5; trial 2: c3 36.0-38.0 -> onset 1.0, duration 2.0
    tmp, data, beh = simulated
    src = tmp / "coded.tsv"
    src.write_text(boris_new([*MARKERS, ("ref", 15.5, 17.0), ("c1", 17.0, 19.5),
                              ("c3", 36.0, 38.0)]))
    (tmp / "map.yaml").write_text("kind: video-coding\n"
                                  "objects: {ref: 0, c1: 1, c2: 2, c3: 3, c4: 4}\ntrial: trial\n")
    assert main(["coding", "import", str(src), "--data", str(data), "-p", "sim01",
                 "--mapping", str(tmp / "map.yaml")]) == 0
    assert "3 video-coded touches in 2 trials" in capsys.readouterr().out
    touches = read_table(beh / "sub-sim01_ses-01_task-fabric4afc_events.tsv")
    video = touches[touches["source"] == "video"]
    assert list(zip(video["trial"], video["onset"], video["duration"], video["object"],
                    strict=True)) == [(1, 0.5, 1.5, 0), (1, 2.0, 2.5, 1), (2, 1.0, 2.0, 3)]
    trials = read_table(beh / "sub-sim01_ses-01_task-fabric4afc_beh.tsv")
    assert trials["n_touches"].tolist() == [2, 1]
    assert set(trials["agent_kind"]) == {"simulated"}
