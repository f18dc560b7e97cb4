"""The analysis reads a folder's records in one pass per header, as read_table reads each file.

``analysis.load`` joins the rows of every file that shares a header and parses them
with one C-reader call and one validation (hundreds of files in one pass). Whatever a
file holds, the frames must be those :func:`protocols.read_table` gives file by file,
and a fault the error it names (file, row, column). Checked here against
``read_table`` itself on files written by hand: the line breaks, blank lines, short
and long rows, NUL and BOM that the fast path leaves to it.
"""

from __future__ import annotations

import shutil

import pandas as pd
import pytest

from analysis.load import _read_all, load_records
from protocols import TOUCHES, TRIALS, RecordError, find_records, read_table


@pytest.fixture()
def folder(small_records, tmp_path):
    data = tmp_path / "data"
    shutil.copytree(small_records, data)
    return data


def human_touches(data):
    return next(p for p in find_records(data)["touches"] if "sub-01" in p.name)


def same_as_read_table(data) -> None:
    paths = find_records(data)["touches"]
    batched = _read_all(paths, TOUCHES)
    for path, frame in zip(paths, batched, strict=True):
        alone = read_table(path, TOUCHES)
        pd.testing.assert_frame_equal(frame.drop(columns=["file", "row"]), alone)


@pytest.mark.parametrize("edit", [
    lambda t: t,                                                  # as written: one pass
    lambda t: t.replace("\n", "\r\n"),                            # CRLF line ends
    lambda t: t.replace("\n", "\n\n", 3),                         # blank lines
    lambda t: t.replace("\n", "\n \t \n", 1),                     # a line of blanks
    lambda t: t.rstrip("\n"),                                     # no final line end
    lambda t: t + "   ",                                          # blanks after the last
])
def test_odd_but_valid_files_read_as_read_table_reads_them(folder, edit):
    path = human_touches(folder)
    path.write_text(edit(path.read_text(encoding="utf-8")), encoding="utf-8", newline="")
    same_as_read_table(folder)
    assert len(load_records(folder).trials)  # and the whole folder loads


@pytest.mark.parametrize("edit", [
    lambda t: t.replace("\n", "\textra\n", 3),                    # a long row
    lambda t: "\n".join(line.rsplit("\t", 1)[0] if i == 2 else line
                        for i, line in enumerate(t.split("\n"))),  # a short row
    lambda t: "\ufeff" + t,                                       # a BOM before the header
    lambda t: t.replace("video", "vid\x00eo", 1),                 # a NUL in a cell
    lambda t: t.replace("video", "vid\u2028eo", 1),               # a Unicode line break
])
def test_a_fault_is_named_as_read_table_names_it(folder, edit):
    path = human_touches(folder)
    path.write_text(edit(path.read_text(encoding="utf-8")), encoding="utf-8", newline="")
    with pytest.raises(RecordError) as alone:
        read_table(path, TOUCHES)
    with pytest.raises(RecordError) as batched:
        _read_all(find_records(folder)["touches"], TOUCHES)
    assert str(batched.value) == str(alone.value)
    assert path.name in str(batched.value)


def test_a_key_twice_in_one_file_is_named_as_read_table_names_it(folder):
    path = next(p for p in find_records(folder)["trials"] if "sub-01" in p.name)
    lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    path.write_text("".join([*lines, lines[2]]), encoding="utf-8", newline="")
    with pytest.raises(RecordError) as alone:
        read_table(path, TRIALS)
    with pytest.raises(RecordError) as batched:
        _read_all(find_records(folder)["trials"], TRIALS)
    assert str(batched.value) == str(alone.value) and "duplicate row" in str(alone.value)


def test_files_that_share_keys_read_in_one_pass_as_each_alone(small_records, tmp_path,
                                                              monkeypatch):
    # two sites' runs of one strategy (one protocol, one run name) share every key: the key
    # is unique within a file, as read_table checks it, so they still read in one pass
    for site in ("a", "b"):
        shutil.copytree(small_records, tmp_path / site)
    paths = [*find_records(tmp_path / "a")["trials"], *find_records(tmp_path / "b")["trials"]]
    alone = [read_table(p, TRIALS) for p in paths]
    monkeypatch.setattr("analysis.load.read_table", lambda *a: pytest.fail("read alone"))
    for frame, own in zip(_read_all(paths, TRIALS), alone, strict=True):
        pd.testing.assert_frame_equal(frame.drop(columns=["file", "row"]), own)
