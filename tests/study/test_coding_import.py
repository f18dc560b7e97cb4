"""`tart coding import`: the import's checks, and BORIS, ELAN and plain CSV made in code.

The layouts of real BORIS and ELAN files, one fixture file each, are tested in
``test_coding_import_boris.py`` and ``test_coding_import_elan.py``; refusals
and sessions without a log in ``test_coding_import_refusals.py``.

The fixtures follow the formats in /work/shared/reference/video-coding-formats.md
(BORIS 8-10 ``export_events.py`` column order; the older column set of BORIS'
own test fixture; an ELAN file with the ``xsi:noNamespaceSchemaLocation``
attribute ELAN always writes). Expected onsets are worked out by hand: a
touch's onset is its video time minus its trial's start in video time.
"""

from __future__ import annotations

import pytest

from protocols import DESIGN, DesignRow, read_sidecar, read_table, write_table
from study.coding import CodingError, import_video_coding, load_mapping
from study.session import SessionRunner
from tart.cli import main

ROWS = [DesignRow("01", 1, 3, "F1", "F2", "F1", "F3", "F4", 2),
        DesignRow("01", 2, 7, "F3", "F3", "F1", "F2", "F4", 1)]

MAPPING = """\
kind: video-coding
objects: {ref: 0, c1: 1, c2: 2, c3: 3, c4: 4}
trial: trial
ignore: [comment]
"""

# Video time = session time + 5 s. Trials (session time) 10-20 and 30-40 -> video 15-25, 35-45.
TOUCHES = [  # code, start, stop (video s)
    ("ref", 15.5, 17.0), ("c1", 17.0, 19.5), ("c2", 20.0, 24.0),
    ("c3", 36.0, 38.0), ("ref", 38.5, 39.0)]
MARKERS = [("trial", 15.0, 25.0), ("trial", 35.0, 45.0)]
# (trial, onset, duration, object) by hand: 15.5-15 = 0.5, 17-15 = 2.0, 20-15 = 5.0;
# 36-35 = 1.0, 38.5-35 = 3.5
EXPECTED = [(1, 0.5, 1.5, 0), (1, 2.0, 2.5, 1), (1, 5.0, 4.0, 2),
            (2, 1.0, 2.0, 3), (2, 3.5, 0.5, 0)]

NEW_HEADER = ["Observation id", "Observation date", "Description", "Observation type", "Source",
              "Time offset (s)", "Coding duration", "Media duration (s)", "FPS (frame/s)",
              "Subject", "Observation duration by subject by observation", "Behavior",
              "Behavioral category", "Modifier #1", "Behavior type", "Start (s)", "Stop (s)",
              "Duration (s)", "Media file name", "Image index start", "Image index stop",
              "Image file path start", "Image file path stop", "Comment start", "Comment stop"]
OLD_HEADER = ["Observation id", "Observation date", "Description", "Media file", "Total length",
              "FPS", "Subject", "Behavior", "Behavioral category", "Modifiers", "Behavior type",
              "Start (s)", "Stop (s)", "Duration (s)", "Comment start", "Comment stop"]


def boris_new(events, subject="No focal subject"):
    """An aggregated-events TSV as BORIS 8-10 writes it."""
    lines = ["\t".join(NEW_HEADER)]
    for code, start, stop in events:  # stop None: a POINT; "open": a STATE never stopped
        kind = "POINT" if stop is None else "STATE"
        stop = None if stop == "open" else stop
        stop_text = "NA" if stop is None else f"{stop:.3f}"
        dur = "NA" if stop is None else f"{stop - start:.3f}"
        lines.append("\t".join([
            "sub01_ses01", "2026-12-01 10:00:00", "", "Media file(s)", "player #1:sess.mp4",
            "0.0", "312.4", "312.400", "30.0", subject, "312.4", code, "touch", "", kind,
            f"{start:.3f}", stop_text, dur, "sess.mp4", "NA", "NA", "NA", "NA", "", ""]))
    return "\n".join(lines) + "\n"


def boris_old(events):
    """The older column set (``Media file``, ``Total length``, ``FPS``, ``Modifiers``), CSV."""
    lines = [",".join(OLD_HEADER)]
    for code, start, stop in events:
        lines.append(",".join(["obs1", "2019-05-01T10:00:00", "", "sess.mp4", "312.4", "30",
                               "No focal subject", code, "", "", "STATE", f"{start}", f"{stop}",
                               f"{stop - start:.3f}", "", ""]))
    return "\n".join(lines) + "\n"


def boris_tabular(rows):
    header = ["Observation id", "Observation date", "Description", "Media file", "Total length",
              "FPS", "Subject", "Behavior", "Behavioral category", "Modifiers",
              "Behavior type", "Time", "Comment"]
    lines = ["\t".join(header)]
    for code, kind, time in rows:
        lines.append("\t".join(["obs1", "2026", "", "sess.mp4", "312.4", "30",
                                "No focal subject", code, "", "", kind, f"{time}", ""]))
    return "\n".join(lines) + "\n"


def eaf(tiers):
    """An ELAN file: {tier: [(start_ms, stop_ms, value)]}."""
    slots, tier_xml, n, a = [], [], 0, 0
    for tier, spans in tiers.items():
        anns = []
        for start, stop, value in spans:
            slots += [f'<TIME_SLOT TIME_SLOT_ID="ts{n + 1}" TIME_VALUE="{start}"/>',
                      f'<TIME_SLOT TIME_SLOT_ID="ts{n + 2}" TIME_VALUE="{stop}"/>']
            a += 1
            anns.append(f'<ANNOTATION><ALIGNABLE_ANNOTATION ANNOTATION_ID="a{a}" '
                        f'TIME_SLOT_REF1="ts{n + 1}" TIME_SLOT_REF2="ts{n + 2}">'
                        f'<ANNOTATION_VALUE>{value}</ANNOTATION_VALUE>'
                        '</ALIGNABLE_ANNOTATION></ANNOTATION>')
            n += 2
        tier_xml.append(f'<TIER LINGUISTIC_TYPE_REF="default-lt" PARTICIPANT="P01" '
                        f'TIER_ID="{tier}">{"".join(anns)}</TIER>')
    return ('<?xml version="1.0" encoding="UTF-8"?>\n'
            '<ANNOTATION_DOCUMENT AUTHOR="" DATE="2026-12-01T10:00:00+00:00" FORMAT="3.0" '
            'VERSION="3.0" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" '
            'xsi:noNamespaceSchemaLocation="http://www.mpi.nl/tools/elan/EAFv3.0.xsd">'
            '<HEADER MEDIA_FILE="" TIME_UNITS="milliseconds">'
            '<MEDIA_DESCRIPTOR MEDIA_URL="file:///data/sess.mp4" MIME_TYPE="video/mp4"/>'
            '<PROPERTY NAME="lastUsedAnnotationId">0</PROPERTY></HEADER>'
            f'<TIME_ORDER>{"".join(slots)}</TIME_ORDER>{"".join(tier_xml)}'
            '<LINGUISTIC_TYPE GRAPHIC_REFERENCES="false" LINGUISTIC_TYPE_ID="default-lt" '
            'TIME_ALIGNABLE="true"/></ANNOTATION_DOCUMENT>\n')


def make_session(tmp_path):
    """A finished two-trial session: trials at session time 10-20 s and 30-40 s."""
    design = write_table(tmp_path / "design.tsv", ROWS, DESIGN)
    data = tmp_path / "data"
    r = SessionRunner(data, "01", "01", design, screening_required=False, wall=lambda: 1000.0)
    for key, t in [("space", 10), ("1", 11), ("a", 20), ("2", 20.5), ("return", 21),
                   ("space", 30), ("2", 31), ("a", 40), ("4", 40.5), ("return", 41)]:
        r.press(key, t, wall=1000.0 + t)
    r.close()
    (tmp_path / "map.yaml").write_text(MAPPING)
    return tmp_path, data, r.paths


@pytest.fixture
def session(tmp_path):
    """A finished two-trial session: trials at session time 10-20 s and 30-40 s."""
    return make_session(tmp_path)


def video_rows(paths):
    t = read_table(paths["touches"])
    video = t[t["source"] == "video"]
    return list(zip(video["trial"], video["onset"], video["duration"], video["object"],
                    strict=True))


def test_boris_new_style_with_trial_markers(session):
    tmp, data, paths = session
    src = tmp / "boris.tsv"
    src.write_text(boris_new(MARKERS + TOUCHES + [("comment", 16.0, None)]))
    result = import_video_coding(src, data, "01", "01", load_mapping(tmp / "map.yaml"))
    assert result.trials_from == "markers" and result.format == "boris"
    assert video_rows(paths) == EXPECTED
    touches = read_table(paths["touches"])
    live = touches[touches["source"] == "live"]
    assert list(zip(live["trial"], live["object"], strict=True)) == [(1, 1), (2, 2)]
    trials = read_table(paths["trials"])
    assert trials["n_touches"].tolist() == [3, 2]
    assert trials["response"].tolist() == [2, 4]  # untouched
    side = read_sidecar(paths["trials"])
    assert side["VideoCoding"]["format"] == "boris" and "Responses" in side


def test_boris_old_style_csv_cut_by_the_session_log(session):
    tmp, data, paths = session
    src = tmp / "boris_old.csv"
    src.write_text(boris_old(TOUCHES))
    mapping = tmp / "nomarker.yaml"
    mapping.write_text("kind: video-coding\nobjects: {ref: 0, c1: 1, c2: 2, c3: 3, c4: 4}\n")
    result = import_video_coding(src, data, "01", "01", load_mapping(mapping), offset=5.0)
    assert result.trials_from == "log"
    assert video_rows(paths) == EXPECTED


def test_boris_tabular_events_are_paired(session):
    tmp, data, paths = session
    rows = []
    for code, start, stop in MARKERS + TOUCHES:
        rows += [(code, "START", start), (code, "STOP", stop)]
    rows.sort(key=lambda r: (r[2], r[1] == "START"))  # STOP before START at the same time
    src = tmp / "tabular.tsv"
    src.write_text(boris_tabular(rows))
    import_video_coding(src, data, "01", "01", load_mapping(tmp / "map.yaml"))
    assert video_rows(paths) == EXPECTED


def test_elan_eaf_via_pympi(session):
    tmp, data, paths = session
    src = tmp / "coding.eaf"
    src.write_text(eaf({
        "touch": [(int(s * 1000), int(e * 1000), c) for c, s, e in TOUCHES],
        "trial": [(int(s * 1000), int(e * 1000), c) for c, s, e in MARKERS]}))
    result = import_video_coding(src, data, "01", "01", load_mapping(tmp / "map.yaml"))
    assert result.format == "elan"
    assert video_rows(paths) == EXPECTED


def test_plain_csv_with_digits_needs_no_mapping(session):
    tmp, data, paths = session
    src = tmp / "plain.csv"
    src.write_text("trial,object,start,stop\n1,0,0.5,2.0\n1,1,2.0,4.5\n1,2,5,9\n"
                   "2,3,1,3\n2,0,3.5,4\n")
    import_video_coding(src, data, "01", "01")
    assert video_rows(paths) == EXPECTED


def test_plain_table_as_xlsx(session):
    # the plain table in a workbook, numbers as numbers (1 -> trial 1, 0 -> object 0): EXPECTED
    import openpyxl

    tmp, data, paths = session
    wb = openpyxl.Workbook()
    for row in [("trial", "object", "start", "stop"), (1, 0, 0.5, 2.0), (1, 1, 2.0, 4.5),
                (1, 2, 5, 9), (2, 3, 1, 3), (2, 0, 3.5, 4)]:
        wb.active.append(row)
    wb.save(tmp / "plain.xlsx")
    result = import_video_coding(tmp / "plain.xlsx", data, "01", "01")
    assert result.format == "csv"
    assert video_rows(paths) == EXPECTED


def test_reimport_replaces_the_earlier_video_touches(session):
    tmp, data, paths = session
    src = tmp / "plain.csv"
    src.write_text("trial,object,start,stop\n1,0,0.5,2.0\n2,3,1,3\n")
    import_video_coding(src, data, "01", "01")
    import_video_coding(src, data, "01", "01")
    assert video_rows(paths) == [(1, 0.5, 1.5, 0), (2, 1.0, 2.0, 3)]
    assert read_table(paths["trials"])["n_touches"].tolist() == [1, 1]


BAD_CASES = {
    "unpaired": ([*MARKERS, ("ref", 15.5, 17.0), ("c1", 17.0, "open")],
                 "row 5: unpaired state 'c1': starts at 17.000 s and never stops"),
    "overlap": ([*MARKERS, ("ref", 15.5, 17.0), ("c1", 16.5, 19.5), ("c3", 36.0, 38.0)],
                "row 5: 'c1' at 16.500-19.500 s overlaps 'ref' at 15.500-17.000 s (row 4)"),
    "outside": ([*MARKERS, *TOUCHES, ("c4", 27.0, 28.0)],
                "row 9: 'c4' at 27.000-28.000 s lies outside every trial"),
    "unknown": (MARKERS + TOUCHES + [("c5", 16.0, 16.2), ("c5", 37.0, 37.1)],
                "row 9: unknown code 'c5' (and 1 more)"),
    "empty trial": (MARKERS + TOUCHES[:3],
                    "trial 2 (35.000-45.000 s) has no video-coded touches"),
    "crosses": ([*MARKERS, *TOUCHES, ("c4", 24.5, 26.0)],
                "'c4' at 24.500-26.000 s crosses the end of trial 1 (15.000-25.000 s)"),
    "marker count": (MARKERS[:1] + TOUCHES[:3],
                     "1 trial markers, but"),
    "point touch": (MARKERS + TOUCHES + [("c2", 21.0, None)],
                    "'c2' at 21.000 s is a point event; a touch must be a state"),
}


@pytest.mark.parametrize("case", sorted(BAD_CASES))
def test_malformed_codings_are_located_and_nothing_is_written(session, case):
    tmp, data, paths = session
    events, message = BAD_CASES[case]
    src = tmp / "boris.tsv"
    src.write_text(boris_new(events))
    before = {k: paths[k].read_bytes() for k in ("trials", "touches")}
    with pytest.raises(CodingError) as error:
        import_video_coding(src, data, "01", "01", load_mapping(tmp / "map.yaml"))
    assert message in str(error.value)
    assert str(src) in str(error.value)
    assert {k: paths[k].read_bytes() for k in ("trials", "touches")} == before


def test_tabular_start_without_stop_is_reported_with_its_time(session):
    tmp, data, _ = session
    src = tmp / "tabular.tsv"
    src.write_text(boris_tabular([("trial", "START", 15.0), ("ref", "START", 15.5),
                                  ("trial", "STOP", 25.0)]))
    with pytest.raises(CodingError, match=r"row 3: unpaired state 'ref': START at 15.500 s "
                                          r"has no STOP"):
        import_video_coding(src, data, "01", "01", load_mapping(tmp / "map.yaml"))


def test_several_subjects_need_a_choice(session):
    tmp, data, _ = session
    src = tmp / "boris.tsv"
    text = boris_new(MARKERS + TOUCHES) + boris_new([("ref", 16, 17)], "Experimenter").split(
        "\n", 1)[1]
    src.write_text(text)
    with pytest.raises(CodingError, match=r"several subjects \(Experimenter, No focal subject\)"):
        import_video_coding(src, data, "01", "01", load_mapping(tmp / "map.yaml"))


def test_bad_mapping_names_the_line(tmp_path):
    path = tmp_path / "map.yaml"
    path.write_text("kind: video-coding\nobjects:\n  ref: 0\n  c9: 9\n")
    with pytest.raises(Exception, match=r"map.yaml: line 2: objects: .*'c9' maps to 9"):
        load_mapping(path)


def test_cli_reports_one_line_per_fault_and_exit_2(session, capsys):
    tmp, data, _ = session
    src = tmp / "boris.tsv"
    src.write_text(boris_new(MARKERS + TOUCHES + [("c5", 16.0, 16.2), ("c4", 27.0, 28.0)]))
    status = main(["coding", "import", str(src), "--data", str(data), "-p", "01",
                   "--mapping", str(tmp / "map.yaml")])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2
    assert len(err) == 2 and all(line.startswith("tart: error: ") for line in err)
    assert main(["coding", "import", str(src).replace("boris", "missing"), "--data", str(data),
                 "-p", "01", "--mapping", str(tmp / "map.yaml")]) == 2


def test_cli_imports_and_prints_counts(session, capsys):
    tmp, data, _ = session
    src = tmp / "boris.tsv"
    src.write_text(boris_new(MARKERS + TOUCHES))
    assert main(["coding", "import", str(src), "--data", str(data), "-p", "01",
                 "--mapping", str(tmp / "map.yaml")]) == 0
    out = capsys.readouterr().out
    assert "5 video-coded touches in 2 trials" in out
    assert "    1      3     1" in out


def test_a_correction_after_the_import_keeps_the_video_touches(session):
    tmp, data, paths = session
    src = tmp / "plain.csv"
    src.write_text("trial,object,start,stop\n1,0,0.5,2.0\n1,1,2.0,4.5\n2,3,1,3\n")
    import_video_coding(src, data, "01", "01")
    r = SessionRunner(data, "01", "01", resume=True)
    r.press("c", 1.0)  # corrects the last confirmed trial (2): 4 -> 1
    r.press("1", 1.1)
    r.press("return", 1.2)
    r.close()
    trials = read_table(paths["trials"])
    assert trials["response"].tolist() == [2, 1]
    assert trials["n_touches"].tolist() == [2, 1]  # still the video counts
    assert video_rows(paths) == [(1, 0.5, 1.5, 0), (1, 2.0, 2.5, 1), (2, 1.0, 2.0, 3)]
    assert "VideoCoding" in read_sidecar(paths["trials"])


def test_log_windows_use_the_confirmed_attempt_of_a_rerun_trial(tmp_path):
    from study.coding.importer import log_trial_windows

    design = write_table(tmp_path / "design.tsv", ROWS[:1], DESIGN)
    r = SessionRunner(tmp_path / "data", "01", "01", design, screening_required=False,
                      wall=lambda: 1000.0)
    r.press("space", 3.0, wall=1003.0)
    r.press("a", 9.0, wall=1009.0)  # answered, never confirmed: then the crash
    del r
    r = SessionRunner(tmp_path / "data", "01", "01", resume=True, wall=lambda: 1020.0)
    for key, t in [("space", 25.0), ("0", 26.0), ("a", 31.5), ("2", 32.0), ("return", 32.5)]:
        r.press(key, t, wall=1000.0 + t)
    # seconds since session_start (wall 1000): the second attempt, 25 to 31.5
    assert log_trial_windows(r.paths["log"]) == {1: (25.0, 31.5)}
    r.close()
