"""Readers of video-coding exports: BORIS (aggregated or tabular events), ELAN, plain CSV.

Each reader returns :class:`CodedEvent` objects in media time (seconds from
the start of the video) and the faults it found, each naming the file and the
row (BORIS, CSV: the line of the file, header = line 1) or the tier and time
(ELAN). Nothing is guessed: an unpaired state is reported with its time, as
BORIS' own "fix unpaired events" command would need it.
"""

from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass
from pathlib import Path

from protocols import RecordError

__all__ = ["CodedEvent", "read_boris", "read_coded", "read_elan", "read_plain_csv"]


@dataclass(frozen=True)
class CodedEvent:
    """One coded event: a state (start and stop) or a point (stop is ``None``)."""

    code: str
    start: float
    stop: float | None
    where: str  # "file: row 12" or "file: tier 'touch'" - for messages
    subject: str | None = None
    trial: int | None = None  # the plain CSV's trial column

    def span(self) -> str:
        if self.stop is None:
            return f"{self.start:.3f} s"
        return f"{self.start:.3f}-{self.stop:.3f} s"


def _key(name: str) -> str:
    """Column names compared without case and spacing ('Start (s)' == 'start(s)')."""
    return re.sub(r"\s+", "", name.strip().lower().lstrip("\ufeff"))


def _number(text: str | None) -> float | None:
    if text is None:
        return None
    text = text.strip()
    if text in ("", "NA", "nan", "NaN", "n/a"):
        return None
    try:
        value = float(text)
    except ValueError:
        return math.nan
    return value


def _read_rows(path: Path) -> tuple[list[str], list[list[str]]]:
    """Header and rows of a TSV or CSV (the delimiter read from the header line)."""
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except FileNotFoundError:
        raise RecordError([f"{path}: no such file"]) from None
    except UnicodeDecodeError as exc:
        raise RecordError([f"{path}: not UTF-8 text (byte {exc.start})"]) from None
    first = text.split("\n", 1)[0]
    delimiter = "\t" if first.count("\t") >= max(1, first.count(",")) else ","
    if path.suffix.lower() == ".tsv":
        delimiter = "\t"
    rows = list(csv.reader(io.StringIO(text), delimiter=delimiter))
    if not rows or not any(c.strip() for c in rows[0]):
        raise RecordError([f"{path}: row 1: empty file; expected a header row"])
    return rows[0], rows[1:]


def _columns(path: Path, header: list[str], wanted: dict[str, str]) -> dict[str, int]:
    index = {_key(name): i for i, name in enumerate(header)}
    found = {role: index[_key(name)] for role, name in wanted.items() if _key(name) in index}
    missing = [name for role, name in wanted.items() if role not in found]
    if missing:
        raise RecordError([f"{path}: row 1: no column(s) {', '.join(repr(m) for m in missing)} "
                           f"(found: {', '.join(h for h in header if h)})"])
    return found


def read_boris(path: str | Path) -> tuple[list[CodedEvent], list[str]]:
    """Read a BORIS events export (TSV or CSV).

    The "aggregated events" export (one row per state, ``Start (s)`` and
    ``Stop (s)``) is read in any BORIS version: columns are found by name,
    ignoring case and spaces, and only ``Subject``, ``Behavior``, ``Behavior
    type``, ``Start (s)`` and ``Stop (s)`` are used. The "tabular events"
    export (one ``Time`` column, ``START``/``STOP``/``POINT`` rows) is paired
    here, START with the next STOP of the same subject and behaviour.

    Returns
    -------
    events, faults
        The coded events and one located message per fault (unpaired states,
        unreadable times).
    """
    path = Path(path)
    header, rows = _read_rows(path)
    keys = {_key(h) for h in header}
    base = {"subject": "Subject", "behavior": "Behavior", "type": "Behavior type"}
    if _key("Start (s)") in keys or _key("Time") not in keys:
        cols = _columns(path, header, {**base, "start": "Start (s)", "stop": "Stop (s)"})
        return _boris_aggregated(path, rows, cols)
    cols = _columns(path, header, {**base, "time": "Time"})
    return _boris_tabular(path, rows, cols)


def _cell(row: list[str], i: int) -> str:
    return row[i].strip() if i < len(row) else ""


def _boris_aggregated(path: Path, rows: list[list[str]],
                      cols: dict[str, int]) -> tuple[list[CodedEvent], list[str]]:
    events, faults = [], []
    for line, row in enumerate(rows, start=2):
        if not any(c.strip() for c in row):
            continue
        where = f"{path}: row {line}"
        code, kind = _cell(row, cols["behavior"]), _cell(row, cols["type"]).upper()
        subject = _cell(row, cols["subject"]) or None
        start, stop = _number(_cell(row, cols["start"])), _number(_cell(row, cols["stop"]))
        if start is None or math.isnan(start):
            faults.append(f"{where}: column 'Start (s)': {_cell(row, cols['start'])!r} is not a "
                          "time in seconds")
            continue
        if kind == "POINT":
            events.append(CodedEvent(code, start, None, where, subject))
            continue
        if kind != "STATE":
            faults.append(f"{where}: column 'Behavior type': {kind!r} is not STATE or POINT")
            continue
        if stop is None:
            faults.append(f"{where}: unpaired state {code!r}: starts at {start:.3f} s and never "
                          "stops (fix unpaired events in BORIS)")
            continue
        if math.isnan(stop) or stop < start:
            faults.append(f"{where}: column 'Stop (s)': {_cell(row, cols['stop'])!r} is not a time "
                          f"at or after the start ({start:.3f} s)")
            continue
        events.append(CodedEvent(code, start, stop, where, subject))
    return events, faults


def _boris_tabular(path: Path, rows: list[list[str]],
                   cols: dict[str, int]) -> tuple[list[CodedEvent], list[str]]:
    events, faults = [], []
    open_: dict[tuple[str | None, str], tuple[float, int]] = {}
    for line, row in enumerate(rows, start=2):
        if not any(c.strip() for c in row):
            continue
        where = f"{path}: row {line}"
        code, kind = _cell(row, cols["behavior"]), _cell(row, cols["type"]).upper()
        subject = _cell(row, cols["subject"]) or None
        time = _number(_cell(row, cols["time"]))
        if time is None or math.isnan(time):
            faults.append(f"{where}: column 'Time': {_cell(row, cols['time'])!r} is not a time "
                          "in seconds")
            continue
        key = (subject, code)
        if kind == "POINT":
            events.append(CodedEvent(code, time, None, where, subject))
        elif kind == "START":
            if key in open_:
                t0, l0 = open_[key]
                faults.append(f"{path}: row {l0}: unpaired state {code!r}: START at {t0:.3f} s "
                              f"has no STOP before the next START (row {line}, {time:.3f} s)")
            open_[key] = (time, line)
        elif kind == "STOP":
            if key not in open_:
                faults.append(f"{where}: unpaired state {code!r}: STOP at {time:.3f} s without "
                              "a START")
                continue
            t0, l0 = open_.pop(key)
            events.append(CodedEvent(code, t0, time, f"{path}: rows {l0}-{line}", subject))
        else:
            faults.append(f"{where}: column 'Behavior type': {kind!r} is not START, STOP or "
                          "POINT")
    for (_subject, code), (t0, l0) in sorted(open_.items(), key=lambda kv: kv[1][1]):
        faults.append(f"{path}: row {l0}: unpaired state {code!r}: START at {t0:.3f} s has no "
                      "STOP")
    return events, faults


def read_elan(path: str | Path, tiers: list[str] | None = None
              ) -> tuple[list[CodedEvent], list[str]]:
    """Read an ELAN ``.eaf`` file with pympi-ling: every annotation of the chosen tiers.

    Times are converted from milliseconds to seconds. ``tiers`` (default: all)
    names the tiers to read; a missing one is a fault.
    """
    try:
        from pympi.Elan import Eaf
    except ImportError:  # pragma: no cover - pympi-ling is a declared dependency
        raise RecordError([f"{path}: reading ELAN files needs pympi-ling "
                           "(pip install pympi-ling)"]) from None
    path = Path(path)
    if not path.is_file():
        raise RecordError([f"{path}: no such file"])
    try:
        eaf = Eaf(str(path))
    except Exception as exc:  # pympi raises KeyError, ParseError, ... on a bad file
        raise RecordError([f"{path}: not a readable ELAN .eaf file "
                           f"({type(exc).__name__}: {exc})"]) from None
    names = list(eaf.get_tier_names())
    faults = [f"{path}: no tier {t!r} (tiers: {', '.join(names)})" for t in tiers or []
              if t not in names]
    events = []
    for tier in tiers or names:
        if tier not in names:
            continue
        participant = eaf.tiers[tier][2].get("PARTICIPANT") or None
        for start, stop, value in sorted(eaf.get_annotation_data_for_tier(tier)):
            s0, s1 = start / 1000.0, stop / 1000.0
            where = f"{path}: tier {tier!r} at {s0:.3f} s"
            events.append(CodedEvent(str(value).strip(), s0, s1, where, participant))
    return events, faults


def read_plain_csv(path: str | Path) -> tuple[list[CodedEvent], list[str]]:
    """Read a plain CSV (or TSV) of touches: ``trial, object, start, stop``.

    ``start`` and ``stop`` are seconds from the trial's start; ``object`` is
    0-4 or a code of the mapping file.
    """
    path = Path(path)
    header, rows = _read_rows(path)
    cols = _columns(path, header, {"trial": "trial", "object": "object", "start": "start",
                                   "stop": "stop"})
    events, faults = [], []
    for line, row in enumerate(rows, start=2):
        if not any(c.strip() for c in row):
            continue
        where = f"{path}: row {line}"
        trial_text = _cell(row, cols["trial"])
        if not re.fullmatch(r"\d+", trial_text) or int(trial_text) < 1:
            faults.append(f"{where}: column 'trial': {trial_text!r} is not a trial number")
            continue
        start, stop = _number(_cell(row, cols["start"])), _number(_cell(row, cols["stop"]))
        bad = [(name, v) for name, v in (("start", start), ("stop", stop))
               if v is None or math.isnan(v) or v < 0]
        if bad:
            name = bad[0][0]
            faults.append(f"{where}: column '{name}': {_cell(row, cols[name])!r} is not a time "
                          "in seconds (>= 0)")
            continue
        assert start is not None and stop is not None
        if stop < start:
            faults.append(f"{where}: column 'stop': {stop} is before the start ({start})")
            continue
        events.append(CodedEvent(_cell(row, cols["object"]), start, stop, where,
                                 trial=int(trial_text)))
    return events, faults


FORMATS = ("boris", "elan", "csv")


def read_coded(path: str | Path, fmt: str | None = None, tiers: list[str] | None = None
               ) -> tuple[str, list[CodedEvent], list[str]]:
    """Read a coding file of format ``fmt`` (default: from the extension and header).

    ``.eaf`` is ELAN; a TSV/CSV whose header has ``Behavior`` is BORIS,
    otherwise the plain ``trial, object, start, stop`` CSV.
    """
    path = Path(path)
    if fmt is None:
        if path.suffix.lower() == ".eaf":
            fmt = "elan"
        else:
            header, _ = _read_rows(path)
            fmt = "boris" if _key("Behavior") in {_key(h) for h in header} else "csv"
    if fmt == "boris":
        return fmt, *read_boris(path)
    if fmt == "elan":
        return fmt, *read_elan(path, tiers)
    if fmt == "csv":
        return fmt, *read_plain_csv(path)
    raise RecordError([f"{path}: unknown coding format {fmt!r} (one of {', '.join(FORMATS)})"])
