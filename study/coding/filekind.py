"""What a coding file is, from its name and first bytes; files that are not exports are refused.

BORIS saves and exports many kinds of file; only its event exports (tabular
or aggregated, as TSV, CSV or XLSX) hold the events an import needs. A
project file, an HTML table or a pickle would otherwise fail with a message
about missing columns that does not say what to do, so each is refused with
one line saying what the file is and how to get an export from BORIS.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Literal

from study.coding.errors import CodingError

__all__ = ["EXPORT_HINT", "sniff"]

EXPORT_HINT = ("in BORIS open the project and use Observations > Export events > Tabular events "
               "(or Aggregated events), saved as TSV, CSV or XLSX")

# suffix -> what the file is (BORIS's other outputs, and spreadsheets this import does not read)
_NOT_EVENTS = {
    ".ods": "an OpenDocument spreadsheet (.ods), which this import does not read",
    ".xls": "an Excel 97-2003 workbook (.xls), which this import does not read",
    ".pkl": "BORIS's pandas export (a Python pickle), which is never read: unpickling runs code",
    ".pickle": "a Python pickle, which is never read: unpickling runs code",
    ".rds": "BORIS's R data frame export (.rds), which this import does not read",
    ".sql": "BORIS's SQL dump of aggregated events, which this import does not read",
    ".sds": "BORIS's SDIS export, which this import does not read",
    ".tbs": "BORIS's timed behavioural sequences, which this import does not read",
    ".dat": "BORIS's JWatcher export, which this import does not read",
}


def _refuse(path: Path, what: str) -> CodingError:
    return CodingError([f"{path}: {what}, not an export of events; {EXPORT_HINT}"])


def sniff(path: str | Path) -> Literal["elan", "xlsx", "text"]:
    """Say how to read a coding file, or refuse it in one line naming what it is.

    Parameters
    ----------
    path : str or Path
        The coding file.

    Returns
    -------
    {"elan", "xlsx", "text"}
        An ELAN ``.eaf``; an XLSX workbook; text (TSV or CSV).

    Raises
    ------
    CodingError
        One line: the file is missing, is a folder, or is not an export of
        events (a ``.boris`` project, an HTML table, an ``.ods``/``.xls``
        workbook, a pickle, ...), with how to export events from BORIS.
    """
    path = Path(path)
    if not path.exists():
        raise CodingError([f"{path}: no such file"])
    if path.is_dir():
        raise CodingError([f"{path}: a folder, not a coding file"])
    name = path.name.lower()
    if name.endswith((".boris", ".boris.gz")):
        raise _refuse(path, "a BORIS project file (the whole project as JSON)")
    suffix = path.suffix.lower()
    if suffix in _NOT_EVENTS:
        raise _refuse(path, _NOT_EVENTS[suffix])
    with path.open("rb") as f:
        head = f.read(4096)
    if head.startswith(b"PK\x03\x04"):
        return "xlsx"
    if head.startswith(b"\xd0\xcf\x11\xe0"):
        raise _refuse(path, "an Excel 97-2003 workbook (.xls), which this import does not read")
    if head.startswith(b"\x1f\x8b"):
        raise _refuse(path, "a gzip-compressed file (a compressed BORIS project?)")
    text = head.decode("utf-8", errors="replace").lstrip("\ufeff \t\r\n").lower()
    if suffix == ".eaf" or (text.startswith("<?xml") and "<annotation_document" in text):
        return "elan"
    if text.startswith("<"):
        if "<table" in text or "<html" in text or "<!doctype html" in text:
            raise _refuse(path, "an HTML table (BORIS's HTML export is for reading, not for "
                                "import)")
        raise _refuse(path, "an XML or HTML file that is not an ELAN .eaf")
    if text.startswith("{"):
        raise _refuse(path, _json_kind(path))
    return "text"


def _json_kind(path: Path) -> str:
    try:
        data = json.loads(path.read_text(encoding="utf-8-sig"))
    except (ValueError, UnicodeDecodeError, RecursionError):
        return "JSON (or text starting with '{')"
    if isinstance(data, dict) and "observations" in data and "behaviors_conf" in data:
        return "a BORIS project file (the whole project as JSON)"
    return "a JSON file"
