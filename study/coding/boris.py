"""BORIS event exports of versions 7 to 9, tabular or aggregated, as TSV, CSV or XLSX.

Read from BORIS's own export code (``export_observation.py``,
``export_events.py`` and, before 8.6, ``core.py``), tag by tag:

========================  =============================================================
layout                    what BORIS writes
========================  =============================================================
tabular, 7.0 – 8.9        a preamble (``Observation id``, ``Media file(s)``, ``Player #1``,
                          ``Observation date``, ``Description``, ``Time offset (s)``,
                          independent variables, blank rows), then ``Time, Media file path,
                          Total length, FPS, Subject, Behavior, Behavioral category,
                          [Modifier 1 …], Comment, Status``; ``Status`` is START, STOP or POINT
tabular, 8.9.4 – 9.x      no preamble; ``Observation id, …, Subject, Behavior, Behavioral
                          category, [Modifier #1 …], Behavior type, Time, Media file name,
                          Image index, Image file path, Comment``; ``Behavior type`` is START,
                          STOP or POINT
aggregated, 7.x           ``Observation id, Observation date, Description, Media file, Total
                          length, FPS, …, Subject, Behavior, Behavioral category, Modifiers,
                          Behavior type, Start (s), Stop (s), Duration (s), Comment start,
                          Comment stop``; modifiers of several sets joined by ``|``
aggregated, 8.0 – 8.9     ``Observation type, Source, Total length, FPS``, ``Observation
                          duration by subject by observation``, one ``Modifiers`` column,
                          image columns
aggregated, 8.9.4 – 9.x   ``Modifier #1 …`` columns; later ``Media duration (s)``,
                          ``FPS (frame/s)``, ``Media file name``, ``Time offset (s)``,
                          ``Coding duration``
========================  =============================================================

(BORIS's tabular export lost its preamble between 8.9 and 8.9.4, not at 8.11.)
Columns are found by name, ignoring case and spaces, and the header row is
the first row holding ``Subject``, ``Behavior`` and either ``Time`` with
``Status`` or ``Behavior type`` (tabular) or ``Behavior type``, ``Start (s)``
and ``Stop (s)`` (aggregated): the preamble above it is skipped.

Subjects: the tabular export writes events of no focal subject with an
empty ``Subject`` cell, the aggregated export as ``No focal subject``; both
read as ``No focal subject``. A tabular state is a START row paired with the
next STOP row of the same subject, behaviour and modifiers (BORIS's own rule,
``project_functions.events_start_stop``). Times are media times as BORIS
writes them (media position plus the observation's ``Time offset (s)``).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

from study.coding.cells import Sheet, read_cells
from study.coding.errors import CodingError
from study.coding.events import CodedEvent, subject_name

__all__ = ["BorisExport", "header_key", "read_boris", "read_boris_export"]

HEADER_SEARCH_ROWS = 500


def header_key(name: str) -> str:
    """A column name compared without case and spacing (``'Start (s)' == 'start(s)'``).

    >>> header_key(" Start (s) "), header_key("Modifier #2")
    ('start(s)', 'modifier#2')
    """
    return re.sub(r"\s+", "", name.strip().lower().lstrip("\ufeff"))


def number(text: str) -> float | None:
    """A time cell: ``None`` when empty or NA, NaN when not a number."""
    text = text.strip()
    if text in ("", "NA", "nan", "NaN", "n/a"):
        return None
    try:
        return float(text)
    except ValueError:
        return math.nan


@dataclass(frozen=True)
class BorisExport:
    """The events of a BORIS export and how it was laid out.

    Attributes
    ----------
    layout : str
        E.g. ``"BORIS tabular events, 7.0-8.9 (preamble, Status)"``.
    events : list of CodedEvent
        In media time.
    faults : list of str
        One located line per fault (unpaired states, unreadable times).
    """

    layout: str
    events: list[CodedEvent]
    faults: list[str]


@dataclass(frozen=True)
class _Header:
    row: int  # index in sheet.rows
    columns: dict[str, int]  # header_key -> column index (first occurrence)
    names: list[str]
    style: str  # "tabular" or "aggregated"


def _find_header(sheet: Sheet) -> _Header | None:
    for i, row in enumerate(sheet.rows[:HEADER_SEARCH_ROWS]):
        columns: dict[str, int] = {}
        for j, cell in enumerate(row):
            if cell:
                columns.setdefault(header_key(cell), j)
        if "behavior" not in columns or "subject" not in columns:
            continue
        if {"behaviortype", "start(s)", "stop(s)"} <= columns.keys():
            return _Header(i, columns, row, "aggregated")
        if "time" in columns and ("status" in columns or "behaviortype" in columns):
            return _Header(i, columns, row, "tabular")
    return None


def _layout(header: _Header) -> str:
    cols = header.columns
    if header.style == "tabular":
        if "behaviortype" in cols:
            return "BORIS tabular events, 8.9.4 or later (Behavior type)"
        return "BORIS tabular events, 7.0-8.9 (preamble, Status)"
    if "modifiers" in cols:
        if "source" in cols:
            return "BORIS aggregated events, 8.0-8.9 (Source, Modifiers)"
        return "BORIS aggregated events, 7.x (Media file, Modifiers)"
    return "BORIS aggregated events, 8.9.4 or later (Modifier #n)"


def _cell(row: list[str], i: int | None) -> str:
    return row[i].strip() if i is not None and i < len(row) else ""


class _Rows:
    """The cells of the rows below a header, by role."""

    def __init__(self, sheet: Sheet, header: _Header):
        self.sheet, self.header = sheet, header
        cols = header.columns
        numbered = []
        for k, j in cols.items():
            m = re.fullmatch(r"modifier#?(\d+)", k)
            if m:
                numbered.append((int(m.group(1)), j))
        self.modifier_columns = [j for _, j in sorted(numbered)]
        self.joined_modifiers = cols.get("modifiers")
        self.observation = None
        for row in sheet.rows[:header.row]:  # the tabular preamble of BORIS 7-8.9
            if row and header_key(row[0]) == "observationid" and len(row) > 1 and row[1]:
                self.observation = row[1]
                break

    def name(self, key: str) -> str:
        return self.header.names[self.header.columns[key]]

    def get(self, row: list[str], key: str) -> str:
        return _cell(row, self.header.columns.get(key))

    def modifiers(self, row: list[str]) -> tuple[str, ...]:
        if self.modifier_columns:
            values = [_cell(row, j) for j in self.modifier_columns]
        else:
            text = _cell(row, self.joined_modifiers)
            values = text.split("|") if text else []
        return tuple("" if v.strip() == "None" else v.strip() for v in values)

    def each(self):
        """``(line, row)`` of every non-empty row below the header (line = 1-based row)."""
        for i in range(self.header.row + 1, len(self.sheet.rows)):
            row = self.sheet.rows[i]
            if any(c for c in row):
                yield i + 1, row

    def event(self, row: list[str], code: str, start: float, stop: float | None,
              where: str) -> CodedEvent:
        return CodedEvent(code, start, stop, where, subject_name(self.get(row, "subject")),
                          modifiers=self.modifiers(row),
                          observation=self.get(row, "observationid") or self.observation)


def read_boris_export(path: str | Path) -> BorisExport:
    """Read any BORIS 7-9 events export (tabular or aggregated; TSV, CSV or XLSX).

    Parameters
    ----------
    path : str or Path
        The export.

    Returns
    -------
    BorisExport
        The layout found, the events and the located faults.

    Raises
    ------
    CodingError
        One line when the file is not a BORIS events export (no header row
        found), is not an export at all (a project, HTML, ...), or a workbook
        has events on several sheets.
    """
    path = Path(path)
    found = [(sheet, h) for sheet in read_cells(path) if (h := _find_header(sheet))]
    if not found:
        first = next(row for sheet in read_cells(path) for row in sheet.rows if any(row))
        raise CodingError([
            f"{path}: not a BORIS events export: no row (of the first {HEADER_SEARCH_ROWS}) has "
            "the columns Subject, Behavior and either Time with Status or Behavior type "
            "(tabular events) or Behavior type, Start (s) and Stop (s) (aggregated events) "
            f"(the first row holds: {', '.join(c for c in first if c)[:120]})"])
    if len(found) > 1:
        raise CodingError([f"{path}: events on several sheets "
                           f"({', '.join(repr(s.name) for s, _ in found)}); keep the sheet of "
                           "one observation, or export one observation per file"])
    sheet, header = found[0]
    rows = _Rows(sheet, header)
    if header.style == "aggregated":
        events, faults = _aggregated(rows)
    else:
        events, faults = _tabular(rows)
    return BorisExport(_layout(header), events, faults)


def read_boris(path: str | Path) -> tuple[list[CodedEvent], list[str]]:
    """The events and faults of a BORIS export (see :func:`read_boris_export`)."""
    export = read_boris_export(path)
    return export.events, export.faults


def _aggregated(rows: _Rows) -> tuple[list[CodedEvent], list[str]]:
    events, faults = [], []
    start_name, stop_name, type_name = rows.name("start(s)"), rows.name("stop(s)"), \
        rows.name("behaviortype")
    for line, row in rows.each():
        where = rows.sheet.where(line)
        code, kind = rows.get(row, "behavior"), rows.get(row, "behaviortype").upper()
        start_text, stop_text = rows.get(row, "start(s)"), rows.get(row, "stop(s)")
        start, stop = number(start_text), number(stop_text)
        if start is None or math.isnan(start):
            faults.append(f"{where}: column {start_name!r}: {start_text!r} is not a time in "
                          "seconds")
            continue
        if kind == "POINT":
            events.append(rows.event(row, code, start, None, where))
            continue
        if kind != "STATE":
            faults.append(f"{where}: column {type_name!r}: {kind!r} is not STATE or POINT")
            continue
        if stop is None:
            faults.append(f"{where}: unpaired state {code!r}: starts at {start:.3f} s and never "
                          "stops (fix unpaired events in BORIS)")
            continue
        if math.isnan(stop) or stop < start:
            faults.append(f"{where}: column {stop_name!r}: {stop_text!r} is not a time at or "
                          f"after the start ({start:.3f} s)")
            continue
        events.append(rows.event(row, code, start, stop, where))
    return events, faults


def _tabular(rows: _Rows) -> tuple[list[CodedEvent], list[str]]:
    events, faults = [], []
    type_key = "behaviortype" if "behaviortype" in rows.header.columns else "status"
    type_name, time_name = rows.name(type_key), rows.name("time")
    open_: dict[tuple[str, str, tuple[str, ...]], tuple[float, int, list[str]]] = {}
    for line, row in rows.each():
        where = rows.sheet.where(line)
        code, kind = rows.get(row, "behavior"), rows.get(row, type_key).upper()
        time_text = rows.get(row, "time")
        time = number(time_text)
        if time is None or math.isnan(time):
            faults.append(f"{where}: column {time_name!r}: {time_text!r} is not a time in "
                          "seconds")
            continue
        key = (subject_name(rows.get(row, "subject")), code, rows.modifiers(row))
        if kind == "POINT":
            events.append(rows.event(row, code, time, None, where))
        elif kind == "START":
            if key in open_:
                t0, l0, _ = open_[key]
                faults.append(f"{rows.sheet.where(l0)}: unpaired state {code!r}: START at "
                              f"{t0:.3f} s has no STOP before the next START (row {line}, "
                              f"{time:.3f} s)")
            open_[key] = (time, line, row)
        elif kind == "STOP":
            if key not in open_:
                faults.append(f"{where}: unpaired state {code!r}: STOP at {time:.3f} s without "
                              "a START")
                continue
            t0, l0, first = open_.pop(key)
            if time < t0:
                faults.append(f"{rows.sheet.rows_where(l0, line)}: state {code!r} stops at "
                              f"{time:.3f} s, before its START at {t0:.3f} s")
                continue
            events.append(rows.event(first, code, t0, time, rows.sheet.rows_where(l0, line)))
        else:
            faults.append(f"{where}: column {type_name!r}: {kind!r} is not START, STOP or POINT")
    for (_subject, code, _mods), (t0, l0, _) in sorted(open_.items(), key=lambda kv: kv[1][1]):
        faults.append(f"{rows.sheet.where(l0)}: unpaired state {code!r}: START at {t0:.3f} s "
                      "has no STOP")
    return events, faults
