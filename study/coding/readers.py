"""Which reader a coding file needs: BORIS, ELAN or a plain table.

The readers are :mod:`~study.coding.boris`, :mod:`~study.coding.elan` and
:mod:`~study.coding.plain`.

Each reader returns :class:`~study.coding.events.CodedEvent` objects in media
time (plain tables: trial time) and the faults it found, each naming the
file and the row (the row of the file or spreadsheet, header included) or
the tier and time (ELAN). Nothing is guessed: an unpaired state is reported
with its time, as BORIS' own "fix unpaired events" command would need it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from study.coding.boris import read_boris, read_boris_export
from study.coding.cells import read_cells
from study.coding.elan import read_elan
from study.coding.errors import CodingError
from study.coding.events import CodedEvent
from study.coding.filekind import sniff
from study.coding.plain import is_plain_header, read_plain_csv

__all__ = [
    "FORMATS",
    "CodedEvent",
    "Coding",
    "read_boris",
    "read_coded",
    "read_elan",
    "read_plain_csv",
]

FORMATS = ("boris", "elan", "csv")


@dataclass(frozen=True)
class Coding:
    """What a coding file holds.

    Attributes
    ----------
    format : {"boris", "elan", "csv"}
        The tool.
    layout : str
        The layout read, e.g. ``"BORIS tabular events, 7.0-8.9 (preamble, Status)"``.
    events : list of CodedEvent
        The coded events.
    faults : list of str
        One located line per fault.
    """

    format: str
    layout: str
    events: list[CodedEvent]
    faults: list[str]


def _format_of(path: Path) -> str:
    if sniff(path) == "elan":
        return "elan"
    rows = read_cells(path)[0].rows
    return "csv" if rows and is_plain_header(rows[0]) else "boris"


def read_coded(path: str | Path, fmt: str | None = None, tiers: list[str] | None = None
               ) -> Coding:
    """Read a coding file of format ``fmt`` (default: from the file).

    Parameters
    ----------
    path : str or Path
        The coding file.
    fmt : {"boris", "elan", "csv"}, optional
        Force a format. By default an ELAN file is known by its content (or
        ``.eaf``), a table whose first row names ``trial, object, start,
        stop`` is plain, and any other table is read as a BORIS export
        (whose header row may lie below a preamble).
    tiers : list of str, optional
        ELAN tiers to read (default: all).

    Returns
    -------
    Coding

    Raises
    ------
    CodingError
        One line when the file cannot be read as that format at all.
    """
    path = Path(path)
    if fmt is None:
        fmt = _format_of(path)
    if fmt == "boris":
        export = read_boris_export(path)
        return Coding(fmt, export.layout, export.events, export.faults)
    if fmt == "elan":
        events, faults = read_elan(path, tiers)
        return Coding(fmt, "ELAN .eaf", events, faults)
    if fmt == "csv":
        events, faults = read_plain_csv(path)
        return Coding(fmt, "plain table (trial, object, start, stop)", events, faults)
    raise CodingError([f"{path}: unknown coding format {fmt!r} (one of {', '.join(FORMATS)})"])
