"""The plain touches table: ``trial, object, start, stop`` (CSV, TSV or XLSX), in trial time."""

from __future__ import annotations

import math
import re
from pathlib import Path

from study.coding.boris import header_key, number
from study.coding.cells import read_cells
from study.coding.errors import CodingError
from study.coding.events import CodedEvent

__all__ = ["PLAIN_COLUMNS", "is_plain_header", "read_plain_csv"]

PLAIN_COLUMNS = ("trial", "object", "start", "stop")


def is_plain_header(row: list[str]) -> bool:
    """Whether a header row names every plain column (any case, any order).

    >>> is_plain_header(["Trial", "object", "start", "stop", "note"])
    True
    """
    return set(PLAIN_COLUMNS) <= {header_key(c) for c in row}


def read_plain_csv(path: str | Path) -> tuple[list[CodedEvent], list[str]]:
    """Read a plain table of touches: ``trial, object, start, stop``.

    Parameters
    ----------
    path : str or Path
        CSV, TSV or XLSX (first sheet); header in row 1.

    Returns
    -------
    events, faults
        ``start`` and ``stop`` are seconds from the trial's start; ``object``
        is 0-4 or a code of the mapping file; one located line per fault.

    Raises
    ------
    CodingError
        One line when a column is missing or the file cannot be read.
    """
    path = Path(path)
    sheet = read_cells(path)[0]
    header = sheet.rows[0] if sheet.rows else []
    index: dict[str, int] = {}
    for i, name in enumerate(header):
        index.setdefault(header_key(name), i)
    missing = [c for c in PLAIN_COLUMNS if c not in index]
    if missing:
        raise CodingError([f"{sheet.where(1)}: no column(s) {', '.join(repr(m) for m in missing)} "
                           f"(found: {', '.join(h for h in header if h)}); a plain coding "
                           "has the columns trial, object, start, stop"])

    def cell(row: list[str], name: str) -> str:
        i = index[name]
        return row[i].strip() if i < len(row) else ""

    events, faults = [], []
    for line, row in enumerate(sheet.rows[1:], start=2):
        if not any(c for c in row):
            continue
        where = sheet.where(line)
        trial_text = cell(row, "trial")
        if trial_text.endswith(".0"):  # a spreadsheet's integer
            trial_text = trial_text[:-2]
        if not re.fullmatch(r"\d+", trial_text) or int(trial_text) < 1:
            faults.append(f"{where}: column 'trial': {trial_text!r} is not a trial number")
            continue
        start, stop = number(cell(row, "start")), number(cell(row, "stop"))
        bad = [name for name, v in (("start", start), ("stop", stop))
               if v is None or math.isnan(v) or v < 0]
        if bad:
            faults.append(f"{where}: column '{bad[0]}': {cell(row, bad[0])!r} is not a time "
                          "in seconds (>= 0)")
            continue
        assert start is not None and stop is not None
        if stop < start:
            faults.append(f"{where}: column 'stop': {stop} is before the start ({start})")
            continue
        code = cell(row, "object")
        if code.endswith(".0") and code[:-2].isdigit():
            code = code[:-2]
        events.append(CodedEvent(code, start, stop, where, trial=int(trial_text)))
    return events, faults
