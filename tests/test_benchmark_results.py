"""The benchmarks' results files: appended rows keep their columns."""

from __future__ import annotations

import pytest

from benchmarks._tsv import append_rows, read_rows


def test_rows_are_appended_under_their_own_header_and_other_columns_are_refused(tmp_path):
    path = tmp_path / "probe.tsv"
    append_rows(path, ["a", "b"], [{"a": 1, "b": 2}])
    append_rows(path, ["a", "b"], [{"a": 3, "b": 4}])
    assert read_rows(path) == [{"a": "1", "b": "2"}, {"a": "3", "b": "4"}]
    before = path.read_bytes()
    with pytest.raises(SystemExit, match=r"probe.tsv: its columns \(a, b\) are not this "
                                         r"benchmark's \(a, b, c\)"):
        append_rows(path, ["a", "b", "c"], [{"a": 5, "b": 6, "c": 7}])
    assert path.read_bytes() == before
