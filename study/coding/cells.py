"""The cells of a table file as text: TSV, CSV or an XLSX workbook (through pandas and openpyxl).

Rows keep their place in the file: row ``n`` (1-based) is line ``n`` of a
text file or row ``n`` of the spreadsheet, so a message naming a row finds
it in an editor or in Excel. Empty cells are ``""``.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

from study.coding.errors import CodingError
from study.coding.filekind import sniff

__all__ = ["MAX_TEXT_BYTES", "MAX_WORKBOOK_BYTES", "Sheet", "read_cells"]


@dataclass(frozen=True)
class Sheet:
    """One table of a file: a text file's rows, or one worksheet's.

    Attributes
    ----------
    path : Path
        The file.
    name : str, optional
        The worksheet (``None`` for a text file).
    rows : list of list of str
        Every row, first row first; cells as text, ``""`` when empty.
    several : bool
        Whether the workbook has several worksheets (messages then name the sheet).
    """

    path: Path
    name: str | None
    rows: list[list[str]]
    several: bool = False

    def _prefix(self) -> str:
        if self.several and self.name is not None:
            return f"{self.path}: sheet {self.name!r}: "
        return f"{self.path}: "

    def where(self, row: int) -> str:
        """``"file: row 12"`` (or ``"file: sheet 'x': row 12"`` in a workbook of several sheets)."""
        return f"{self._prefix()}row {row}"

    def rows_where(self, first: int, last: int) -> str:
        """``"file: rows 12-15"``, for a state paired from two rows."""
        return f"{self._prefix()}rows {first}-{last}"


def read_cells(path: str | Path) -> list[Sheet]:
    """Read a TSV, CSV or XLSX file into sheets of text cells.

    The delimiter of a text file is a tab for ``.tsv``, else the one (tab or
    comma) that occurs more often in its first 30 lines.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    list of Sheet
        One sheet for a text file; one per worksheet of a workbook.

    Raises
    ------
    CodingError
        One line: missing, not an export (see :func:`study.coding.filekind.sniff`),
        not UTF-8 text, an unreadable workbook, or an empty file.
    """
    path = Path(path)
    kind = sniff(path)
    if kind == "xlsx":
        sheets = _read_xlsx(path)
    elif kind == "text":
        sheets = [Sheet(path, None, _read_text(path))]
    else:
        raise CodingError([f"{path}: an ELAN .eaf file, not a table (use --format elan)"])
    if not any(any(c for c in row) for sheet in sheets for row in sheet.rows):
        raise CodingError([f"{path}: row 1: empty file; expected a header row"])
    return sheets


MAX_TEXT_BYTES = 256 * 2**20
"""Largest TSV/CSV coding file read (BORIS's export of 100,000 events is some 20 MB)."""


def _read_text(path: Path) -> list[list[str]]:
    size = path.stat().st_size
    if size > MAX_TEXT_BYTES:
        raise CodingError([f"{path}: {size} bytes, over the {MAX_TEXT_BYTES} a coding file may "
                           "be; refused unread"])
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise CodingError([f"{path}: not UTF-8 text (byte {exc.start}); BORIS writes TSV and "
                           "CSV as UTF-8: export again, or save a spreadsheet as XLSX"]) from None
    lines = text.splitlines()[:30]
    tabs, commas = sum(x.count("\t") for x in lines), sum(x.count(",") for x in lines)
    delimiter = "\t" if path.suffix.lower() == ".tsv" or (tabs and tabs >= commas) else ","
    reader = csv.reader(io.StringIO(text), delimiter=delimiter)
    try:
        return [[c.strip() for c in row] for row in reader]
    except csv.Error as exc:  # a cell over csv's field limit (128 kB), a NUL byte
        raise CodingError([f"{path}: row {reader.line_num}: {exc}"]) from None


def _text(value: object) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    return str(value).strip()


MAX_WORKBOOK_BYTES = 128 * 2**20
"""Largest XLSX read, its parts uncompressed as the zip's directory declares them (zipfile
reads no more than that): BORIS's export of 100,000 events is some 20 MB."""

_MAX_WORKBOOK_PARTS = 10_000


def _check_workbook(path: Path) -> None:
    """Refuse a workbook before openpyxl parses it: a zip bomb from the zip's directory, and
    any workbook when openpyxl would parse its XML without defusedxml (entity expansion)."""
    import zipfile

    try:
        import openpyxl.xml
    except ImportError:
        raise CodingError([f"{path}: reading XLSX needs openpyxl "
                           "(pip install 'tart-suite[coding]')"]) from None
    if not openpyxl.xml.DEFUSEDXML:
        raise CodingError([f"{path}: reading XLSX needs defusedxml, which keeps openpyxl from "
                           "expanding XML entities (pip install 'tart-suite[coding]'; "
                           "OPENPYXL_DEFUSEDXML must not be False)"])
    try:
        with zipfile.ZipFile(path) as archive:
            parts = archive.infolist()
    except (zipfile.BadZipFile, OSError) as exc:
        raise CodingError([f"{path}: not a readable XLSX workbook ({exc})"]) from None
    total = sum(part.file_size for part in parts)
    if len(parts) > _MAX_WORKBOOK_PARTS or total > MAX_WORKBOOK_BYTES:
        raise CodingError([f"{path}: its {len(parts)} parts unpack to {total} bytes, over the "
                           f"{MAX_WORKBOOK_BYTES} a coding workbook may hold (a zip bomb?); "
                           "refused unread"])


def _defused_cause(exc: BaseException | None) -> BaseException | None:
    """The defusedxml refusal behind ``exc`` (openpyxl re-raises it as a ValueError)."""
    seen = 0
    while exc is not None and seen < 10:
        if type(exc).__module__.startswith("defusedxml"):
            return exc
        exc, seen = exc.__cause__ or exc.__context__, seen + 1
    return None


def _read_xlsx(path: Path) -> list[Sheet]:
    import pandas as pd

    _check_workbook(path)
    try:
        frames = pd.read_excel(path, sheet_name=None, header=None, dtype=object,
                               engine="openpyxl")
    except ImportError:
        raise CodingError([f"{path}: reading XLSX needs openpyxl "
                           "(pip install 'tart-suite[coding]')"]) from None
    except Exception as exc:  # zipfile.BadZipFile, KeyError, ValueError ... on a bad workbook
        defused = _defused_cause(exc)
        if defused is not None:  # DTDForbidden, EntitiesForbidden, ExternalReferenceForbidden
            raise CodingError([f"{path}: its XML declares entities or a DTD "
                               f"({type(defused).__name__}), which Excel and BORIS never write "
                               "(a 'billion laughs' or external-entity file?); refused unread"]
                              ) from None
        first = (str(exc).strip().splitlines() or [""])[0]  # openpyxl's are paragraphs
        raise CodingError([f"{path}: not a readable XLSX workbook "
                           f"({type(exc).__name__}: {first})"]) from None
    several = len(frames) > 1
    return [Sheet(path, str(name), [[_text(v) for v in row]
                                    for row in frame.itertuples(index=False)], several)
            for name, frame in frames.items()]
