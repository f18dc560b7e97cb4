"""Hostile files on the human side: BORIS workbooks and ELAN files with entity expansion,
external entities or a zip bomb, ELAN's linked media, session logs on ``--resume``,
confusion matrices and catalogues, and labels with ``../``. Each is refused in one line
(exit 2 through ``tart``), the data folder is byte for byte as before, and nothing is
written anywhere else. The bombs run in a child capped in memory and time
(:func:`tests.hostile.run_bounded`).

The workbooks are the BORIS 9 export fixture saved as XLSX (``to_xlsx``) with one part
rewritten; the ELAN files are the ``elan_included.eaf`` fixture with a DTD added.
"""

from __future__ import annotations

import re
import sys
import zipfile
from pathlib import Path

import pytest

from protocols import DESIGN, DesignRow, RecordError, write_table
from study.coding import CodingError, import_video_coding
from study.session import SessionRunner
from study.session.runner import SessionError
from tart.cli import main
from tests.hostile import billion_laughs_entities, billion_laughs_yaml, run_bounded, tree_digest
from tests.study.test_coding_import import MARKERS, TOUCHES, boris_new, make_session
from tests.study.test_coding_import_boris import FIXTURES, to_xlsx

pytest.importorskip("openpyxl", reason="the coding extra is not installed")
pytest.importorskip("defusedxml", reason="the coding extra is not installed")

SHEET = "xl/worksheets/sheet1.xml"


@pytest.fixture
def session(tmp_path):
    return make_session(tmp_path)


def import_refused(session, source: Path, *more: str) -> str:
    """``tart coding import`` in a capped child; assert exit 2, one line, data unchanged."""
    tmp, data, _ = session
    before = tree_digest(tmp)
    status, lines = run_bounded(["coding", "import", str(source), "--data", str(data), "-p",
                                 "01", "-m", str(tmp / "map.yaml"), *more], tmp)
    assert status == 2, lines
    assert len(lines) == 1, lines
    assert tree_digest(tmp) == before
    return lines[0]


def rewritten(workbook: Path, out: Path, part: str, change) -> Path:
    with zipfile.ZipFile(workbook) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for info in src.infolist():
            data = src.read(info)
            dst.writestr(info.filename, change(data) if info.filename == part else data)
    return out


def with_dtd(xml: bytes, dtd: str, entity: str) -> bytes:
    """``xml`` with ``dtd`` before its root and ``&entity;`` as its first text."""
    text = xml.decode("utf-8")
    if text.startswith("<?xml"):
        end = text.index("?>") + 2
        text = text[:end] + dtd + text[end:]
    else:
        text = dtd + text
    return re.sub(r"<t>[^<]*</t>", f"<t>&{entity};</t>", text, count=1).encode("utf-8")


def test_a_workbook_with_entity_expansion_is_refused_unread(session):
    tmp = session[0]
    plain = to_xlsx(FIXTURES / "boris9_tabular.tsv", tmp / "plain.xlsx")
    bomb = rewritten(plain, tmp / "laughs.xlsx", SHEET,
                     lambda xml: with_dtd(xml, billion_laughs_entities(), "lol9"))
    line = import_refused(session, bomb)
    assert line == (f"tart: error: {bomb}: its XML declares entities or a DTD "
                    "(EntitiesForbidden), which Excel and BORIS never write (a 'billion "
                    "laughs' or external-entity file?); refused unread")


def test_a_workbook_with_an_external_entity_never_reads_the_file_it_names(session):
    tmp = session[0]
    secret = tmp / "secret.txt"
    secret.write_text("not for the coding file", encoding="utf-8")
    plain = to_xlsx(FIXTURES / "boris9_tabular.tsv", tmp / "plain.xlsx")
    dtd = f'<!DOCTYPE x [<!ENTITY ext SYSTEM "file://{secret}">]>'
    bomb = rewritten(plain, tmp / "xxe.xlsx", SHEET, lambda xml: with_dtd(xml, dtd, "ext"))
    opened = audited_opens(lambda: refuses(import_video_coding, bomb, session[1], "01", "01"))
    assert str(secret) not in opened


def test_a_workbook_zip_bomb_is_refused_from_its_directory(session):
    tmp = session[0]
    plain = to_xlsx(FIXTURES / "boris9_tabular.tsv", tmp / "plain.xlsx")
    padding = b" " * (200 * 2**20)  # 200 MiB of whitespace: valid XML, ~200 kB deflated

    def padded(xml: bytes) -> bytes:
        return xml.replace(b"<sheetData>", b"<sheetData>" + padding, 1)

    bomb = rewritten(plain, tmp / "bomb.xlsx", SHEET, padded)
    assert bomb.stat().st_size < 2**20
    line = import_refused(session, bomb)
    assert re.fullmatch(rf"tart: error: {re.escape(str(bomb))}: its \d+ parts unpack to \d+ "
                        r"bytes, over the 134217728 a coding workbook may hold \(a zip bomb\?\); "
                        r"refused unread", line), line


def test_a_boris_tsv_cell_past_csvs_field_limit_is_located(session):
    tmp = session[0]
    text = (FIXTURES / "boris9_tabular.tsv").read_text(encoding="utf-8").splitlines()
    cells = text[3].split("\t")
    cells[-1] = "x" * 200_000  # a comment of 200 kB
    text[3] = "\t".join(cells)
    source = tmp / "long.tsv"
    source.write_text("\n".join(text) + "\n", encoding="utf-8")
    line = import_refused(session, source)
    assert line == (f"tart: error: {source}: row 4: field larger than field limit (131072)")


def test_json_nested_past_the_parser_is_still_one_line(session):
    source = session[0] / "deep.txt"
    source.write_text('{"a": ' + "[" * 100_000 + "]" * 100_000 + "}", encoding="utf-8")
    line = import_refused(session, source)
    assert line.startswith(f"tart: error: {source}: JSON (or text starting with '{{')")


ELAN = (FIXTURES / "elan_included.eaf").read_text(encoding="utf-8")


def elan_with(dtd: str, entity: str) -> str:
    head, rest = ELAN.split("?>", 1)
    rest = rest.replace("<ANNOTATION_VALUE>trial</ANNOTATION_VALUE>",
                        f"<ANNOTATION_VALUE>&{entity};</ANNOTATION_VALUE>", 1)
    return f"{head}?>{dtd}{rest}"


def test_an_elan_file_with_entity_expansion_is_refused_unread(session):
    bomb = session[0] / "laughs.eaf"
    bomb.write_text(elan_with(billion_laughs_entities(), "lol9"), encoding="utf-8")
    line = import_refused(session, bomb)
    assert line == (f"tart: error: {bomb}: it declares a DTD (DTDForbidden), which ELAN never "
                    "writes (entity definitions: a 'billion laughs' or external-entity file?); "
                    "refused unread")


def refuses(function, *args) -> None:
    with pytest.raises(CodingError, match="refused unread"):
        function(*args)


def audited_opens(action) -> list[str]:
    """The paths ``open`` was asked for while ``action()`` ran (a Python audit hook)."""
    _RECORDING.append([])
    try:
        action()
    finally:
        opened = _RECORDING.pop()
    return opened


_RECORDING: list[list[str]] = []


def _hook(event: str, args: tuple) -> None:
    if event == "open" and _RECORDING and args and isinstance(args[0], (str, bytes, Path)):
        _RECORDING[-1].append(str(args[0] if not isinstance(args[0], bytes)
                                  else args[0].decode(errors="replace")))


sys.addaudithook(_hook)  # hooks stay for the process; this one records only when asked


def test_an_elan_file_with_an_external_entity_never_reads_the_file_it_names(session):
    tmp, data, _ = session
    secret = tmp / "secret.txt"
    secret.write_text("not for the coding file", encoding="utf-8")
    bad = tmp / "xxe.eaf"
    bad.write_text(elan_with(f'<!DOCTYPE x [<!ENTITY ext SYSTEM "file://{secret}">]>', "ext"),
                   encoding="utf-8")
    opened = audited_opens(lambda: refuses(import_video_coding, bad, data, "01", "01"))
    assert str(secret) not in opened
    assert str(bad) in opened  # the hook does see the file the import reads


def test_the_media_an_elan_file_links_are_never_opened(session, tmp_path):
    """ELAN's MEDIA_URL / RELATIVE_MEDIA_URL and a LINKED_FILE_DESCRIPTOR name files the
    import must not touch: a benign file imports, and none of them is opened."""
    tmp, data, _ = session
    media = tmp / "video" / "sub-01_ses-01.mp4"
    linked = tmp / "video" / "forces.csv"
    media.parent.mkdir()
    media.write_bytes(b"\0" * 64)
    linked.write_text("t,f\n0,1\n", encoding="utf-8")
    text = ELAN.replace('MEDIA_URL="file:///data/video/sub-01_ses-01.mp4"',
                        f'MEDIA_URL="file://{media}" RELATIVE_MEDIA_URL="./video/'
                        f'sub-01_ses-01.mp4"')
    text = text.replace("</HEADER>", f'<LINKED_FILE_DESCRIPTOR LINK_URL="file://{linked}" '
                                     'MIME_TYPE="text/plain"/></HEADER>')
    eaf = tmp / "linked.eaf"
    eaf.write_text(text, encoding="utf-8")
    (tmp / "elan-map.yaml").write_text(
        "kind: video-coding\nobjects: {ref: 0, c1: 1, c2: 2, c3: 3, c4: 4}\n"
        "trial: {tier: trial}\ntiers: [object]\n", encoding="utf-8")
    from study.coding import load_mapping

    mapping = load_mapping(tmp / "elan-map.yaml")
    result: list = []
    opened = audited_opens(lambda: result.append(
        import_video_coding(eaf, data, "01", "01", mapping, dry_run=True)))
    assert result and result[0].touches  # the file was read and its touches found
    assert str(eaf) in opened
    assert not [p for p in opened if "sub-01_ses-01.mp4" in p or "forces.csv" in p]


# --- session logs on --resume ------------------------------------------------------------

ROWS = [DesignRow("01", 1, 3, "F1", "F2", "F1", "F3", "F4", 2)]


def started_session(tmp_path: Path) -> tuple[Path, Path]:
    design = write_table(tmp_path / "design.tsv", ROWS, DESIGN)
    data = tmp_path / "data"
    runner = SessionRunner(data, "01", "01", design, screening_required=False,
                           wall=lambda: 1000.0)
    runner.press("space", 1.0, wall=1001.0)
    runner.close()
    return data, runner.paths["log"]


@pytest.mark.parametrize("case", ["nested", "missing-key", "wrong-type", "start-rows"])
def test_a_session_log_that_cannot_be_replayed_is_one_line_and_left_as_it_is(tmp_path, case):
    data, log = started_session(tmp_path)
    lines = log.read_bytes().splitlines(keepends=True)
    if case == "nested":
        lines.append(b"[" * 100_000 + b"]" * 100_000 + b"\n")
        expected = (rf"{re.escape(str(log))}: line {len(lines)}: not a JSON event "
                    r"\(nested too deeply\)")
    elif case == "missing-key":
        lines.append(b'{"event": "touch", "trial": 1, "t": 2.0}\n')  # no object
        expected = (rf"{re.escape(str(log))}: line {len(lines)}: an event this tool cannot "
                    r"replay \(KeyError: 'object'\); the log is left as it is")
    elif case == "wrong-type":
        lines.append(b'{"event": "touch", "trial": 1, "t": "soon", "object": 1}\n')
        expected = (rf"{re.escape(str(log))}: line {len(lines)}: an event this tool cannot "
                    r"replay \((TypeError|ValueError): .*\); the log is left as it is")
    else:
        lines[0] = lines[0].replace(b'"rows": [', b'"rows": [{"injected": "../x"}, ', 1)
        expected = (rf"{re.escape(str(log))}: line 1: not a session_start this tool wrote "
                    r"\(TypeError: .*\); the log is left as it is")
    log.write_bytes(b"".join(lines))
    before = tree_digest(data)
    with pytest.raises((SessionError, RecordError)) as caught:
        SessionRunner(data, "01", "01", resume=True)
    message = str(caught.value)
    assert "\n" not in message
    assert re.fullmatch(expected, message), message
    assert tree_digest(data) == before


@pytest.mark.parametrize("sidecar", ["[" * 100_000 + "]" * 100_000, '{"Provenance": [1]}'])
def test_a_session_sidecar_nested_past_the_parser_or_misshapen_is_one_line(session, capsys,
                                                                          sidecar):
    tmp, data, paths = session
    paths["trials"].with_suffix(".json").write_text(sidecar, encoding="utf-8")
    source = tmp / "boris.tsv"
    source.write_text(boris_new(TOUCHES + MARKERS), encoding="utf-8")
    before = tree_digest(tmp)
    assert main(["coding", "import", str(source), "--data", str(data), "-p", "01", "-m",
                 str(tmp / "map.yaml")]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    side = paths["trials"].with_suffix(".json")
    assert line in (f"tart: error: {side}: not a valid JSON sidecar (nested too deeply)",
                    f"tart: error: {side}: 'Provenance' is not an object; nothing written")
    assert tree_digest(tmp) == before


# --- fabric tables -----------------------------------------------------------------------


def test_a_catalogue_yaml_bomb_is_refused_before_a_design(tmp_path):
    (tmp_path / "cat.yaml").write_text(billion_laughs_yaml() + "fabrics: *a9\n",
                                       encoding="utf-8")
    status, lines = run_bounded(["design", "--catalogue", "cat.yaml", "--out", "out"], tmp_path)
    assert (status, len(lines)) == (2, 1), lines
    assert lines[0] == ("tart: error: cat.yaml: its aliases expand to more than 100000 nodes "
                        "(a 'billion laughs' file?); refused unread")
    assert not (tmp_path / "out").exists()


def test_a_confusion_matrix_cell_past_csvs_field_limit_is_located(tmp_path, capsys):
    path = tmp_path / "confusion.tsv"
    path.write_text("fabric\tF1\tF2\nF1\t" + "9" * 200_000 + "\t1\nF2\t1\t9\n", encoding="utf-8")
    assert main(["design", "--confusion", str(path), "--k", "4", "--out",
                 str(tmp_path / "out")]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith(f"tart: error: {path}: row 2: field larger than field limit")
    assert not (tmp_path / "out").exists()


def test_a_confusion_matrix_over_the_size_limit_is_refused_unread(tmp_path, capsys):
    from study.fabric_selection import MAX_TABLE_BYTES

    path = tmp_path / "confusion.csv"
    with path.open("w", encoding="utf-8") as handle:
        handle.write("fabric,F1,F2\n")
        handle.write("F1,1,1\n" * (MAX_TABLE_BYTES // 7 + 1))
    assert main(["design", "--confusion", str(path), "--k", "4", "--out",
                 str(tmp_path / "out")]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line == (f"tart: error: {path}: {path.stat().st_size} bytes, over the "
                    f"{MAX_TABLE_BYTES} a fabric table may be; refused unread")


# --- labels ------------------------------------------------------------------------------

LABELS = ["../x", "../../etc", "a/b", ".."]


@pytest.mark.parametrize("label", LABELS)
def test_a_participant_or_session_label_with_a_path_is_refused(session, capsys, label):
    tmp, data, _ = session
    before = tree_digest(tmp)
    source = tmp / "codes.tsv"
    source.write_text("trial\tobject\tstart\tstop\n1\t1\t0.0\t1.0\n", encoding="utf-8")
    for flags, what in ((["-p", label], "participant"), (["-p", "01", "-s", label], "session")):
        assert main(["coding", "import", str(source), "--data", str(data), *flags]) == 2
        (line,) = capsys.readouterr().err.strip().splitlines()
        assert line == f"tart: error: {what} {label!r} must be letters and digits only (BIDS label)"
    assert main(["design", "--fabrics", "F1,F2,F3,F4", "--session", label, "--out",
                 str(tmp / "out")]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line == f"tart: error: session {label!r} must be letters and digits only (BIDS label)"
    source.unlink()
    assert tree_digest(tmp) == before


def test_a_design_file_naming_a_participant_with_a_path_is_refused_at_parse_time(
        tmp_path, capsys):
    design = tmp_path / "design.tsv"
    write_table(design, ROWS, DESIGN)
    design.write_text(design.read_text(encoding="utf-8").replace("\n01\t", "\n../x\t"),
                      encoding="utf-8")
    assert main(["simulate", "participants", "--design", str(design), "--n", "1", "--out",
                 str(tmp_path / "out")]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith(f"tart: error: {design}: row 2: column 'participant': ")
    assert not (tmp_path / "out").exists()
