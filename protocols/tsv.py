"""Reading and writing record tables: UTF-8 TSV, ``n/a`` for missing, a JSON sidecar.

Readers validate every cell against the table's schema and report the first
faults, one line each, naming the file, the row (the line number in the file;
the header is line 1) and the column. Writers validate the same way before
anything touches the disk, then write the sidecar and the table atomically.
"""

from __future__ import annotations

import json
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from protocols.atomic import atomic_write_text
from protocols.errors import RecordError, located
from protocols.records import (
    FABRIC_PATTERN,
    IDENT_PATTERN,
    LABEL_PATTERN,
    SCHEMAS,
    SUBJECT_PATTERN,
    Column,
    TableSchema,
    records_to_frame,
)

__all__ = [
    "MISSING",
    "format_table",
    "parse_table",
    "read_sidecar",
    "read_table",
    "read_text_table",
    "schema_for_path",
    "sidecar_extras",
    "sidecar_path",
    "write_table",
]

MISSING = "n/a"
MAX_FAULTS = 10
_PATTERNS = {"label": LABEL_PATTERN, "fabric": FABRIC_PATTERN, "ident": IDENT_PATTERN,
             "subject": SUBJECT_PATTERN}
PROVENANCE = "Provenance"
"""The sidecar key of a record's provenance (tool, version, command, seed, protocol ...)."""
FORMER_COLUMNS = "Columns"
"""Where earlier versions of the suite kept a sidecar's column dictionary (now at its top
level, as BIDS reads it)."""
_INT = re.compile(r"[+-]?\d+")


def schema_for_path(path: str | Path) -> TableSchema:
    """Pick the schema from a file name: ``*_design.tsv``, ``*_beh.tsv`` (or ``trials.tsv``),
    ``*_events.tsv`` (or ``touches.tsv``), ``*_rounds.tsv``."""
    stem = Path(path).name.removesuffix(".tsv")
    tail = stem.rsplit("_", 1)[-1]
    for schema in SCHEMAS.values():
        if tail in (schema.suffix, schema.name):
            return schema
    known = ", ".join(f"*_{s.suffix}.tsv" for s in SCHEMAS.values())
    raise RecordError([f"{path}: cannot tell the record type from the name (expected {known})"])


def sidecar_path(path: str | Path) -> Path:
    """The JSON sidecar that belongs to a TSV: same stem, ``.json``."""
    return Path(path).with_suffix(".json")


# --- validation ---------------------------------------------------------------------------

def _cell_faults(cells: pd.Series, column: Column) -> tuple[pd.Series, pd.Series, str]:
    """Return (bad mask, typed values, what a good value looks like) for one text column.

    A column of few distinct values (labels, fabrics, small whole numbers: most of a
    record's columns) is checked once per distinct value and the answers spread back
    to its cells, which gives the same mask and values as checking every cell.
    """
    if column.kind != "float" and len(cells) > 64:
        codes, uniques = pd.factorize(cells)
        if 2 * len(uniques) < len(cells) and (codes >= 0).all():
            bad, typed, expect = _distinct_cell_faults(pd.Series(uniques, dtype=cells.dtype),
                                                       column)
            return (pd.Series(bad.to_numpy(dtype=bool)[codes], index=cells.index),
                    pd.Series(typed.array.take(codes), index=cells.index), expect)
    return _distinct_cell_faults(cells, column)


def _distinct_cell_faults(cells: pd.Series, column: Column
                          ) -> tuple[pd.Series, pd.Series, str]:
    missing = cells == MISSING
    present = ~missing
    bad = pd.Series(False, index=cells.index)
    if column.kind in _PATTERNS:
        ok = cells.str.fullmatch(_PATTERNS[column.kind])
        bad = present & ~ok
        typed = cells.where(present, None).astype("string")
        expect = {
            "label": "a label of letters and digits",
            "fabric": "a fabric id of letters and digits",
            "ident": "a name of letters, digits, '_', '.', '-'",
            "subject": "sub-<label> (letters and digits)",
        }[column.kind]
    elif column.kind == "enum":
        bad = present & ~cells.isin(column.levels)
        typed = cells.where(present, None).astype("string")
        expect = "one of " + ", ".join(column.levels)
    elif column.kind == "int":
        ok = cells.str.fullmatch(_INT.pattern)
        bad = present & ~ok
        numbers = pd.to_numeric(cells.where(present & ok), errors="coerce")
        typed = numbers.astype("Int64") if column.nullable else numbers
        expect = "a whole number"
    else:  # float
        numbers = pd.to_numeric(cells.where(present), errors="coerce")
        finite = np.isfinite(numbers.to_numpy(dtype=float, na_value=np.nan))
        bad = present & ~pd.Series(finite, index=cells.index)
        typed = numbers.astype("float64")
        expect = "a finite number"
    if column.minimum is not None or column.maximum is not None:
        values = pd.to_numeric(typed, errors="coerce").astype("float64")
        low = values < column.minimum if column.minimum is not None else False
        high = values > column.maximum if column.maximum is not None else False
        bad = bad | (present & (low | high))
        expect = f"{expect} {_range_text(column.minimum, column.maximum)}"
    if not column.nullable:
        bad = bad | missing
    return bad, typed, expect


def _range_text(low: float | None, high: float | None) -> str:
    def fmt(value: float) -> str:
        return str(int(value)) if float(value).is_integer() else str(value)

    if low is not None and high is not None:
        return f"in [{fmt(low)}, {fmt(high)}]"
    return f">= {fmt(low)}" if low is not None else f"<= {fmt(high)}"


def _known_order(header: list[str], schema: TableSchema, absent: list[str]) -> bool:
    """Whether ``header`` is the schema's column order, or one it had before, less ``absent``."""
    for order in (tuple(schema.column_names), *schema.former_orders):
        if header == [name for name in order if name not in absent]:
            return True
    return False


def parse_table(
    text_frame: pd.DataFrame, schema: TableSchema, path: str | Path | None = None
) -> pd.DataFrame:
    """Validate an all-text frame (as read from a TSV) and return the typed frame.

    Raises :class:`RecordError` listing the first faults, one line each.
    """
    faults: list[tuple[int, int, str]] = []  # (row, column index, message)
    names = schema.column_names
    header = list(text_frame.columns)
    # columns added to a schema later: a file written before them reads as n/a
    absent = [c.name for c in schema.columns if c.optional and c.name not in header]
    if absent:
        text_frame = text_frame.assign(**{name: MISSING for name in absent})
    missing_cols = [n for n in names if n not in header and n not in absent]
    extra_cols = [n for n in header if n not in names]
    if missing_cols or extra_cols:
        lines = []
        if missing_cols:
            lines.append(f"{located(path, 1)}: missing column(s) {', '.join(missing_cols)}")
        if extra_cols:
            lines.append(f"{located(path, 1)}: unknown column(s) {', '.join(extra_cols)} "
                         f"(a {schema.name} table has: {', '.join(names)})")
        raise RecordError(lines)
    if not _known_order(header, schema, absent):
        raise RecordError([f"{located(path, 1)}: columns must be in the order {', '.join(names)}"])

    frame = text_frame[names].reset_index(drop=True)
    typed: dict[str, pd.Series] = {}
    for index, column in enumerate(schema.columns):
        cells = frame[column.name].astype(str)
        bad, values, expect = _cell_faults(cells, column)
        typed[column.name] = values
        for row in np.flatnonzero(bad.to_numpy()):
            value = cells.iloc[row]
            shown = "an empty cell (write n/a for a missing value)" if value == "" else repr(value)
            if value == MISSING:
                shown = "n/a, but a value is required"
            faults.append((int(row), index, f"{shown} is not {expect}" if value not in
                           ("", MISSING) else shown))
    if not faults:
        result = pd.DataFrame(typed)
        for check in schema.row_checks:
            bad, column_name, message = check(result)
            for row in np.flatnonzero(bad.to_numpy()):
                faults.append((int(row), names.index(column_name), message))
        if schema.key and not faults:
            duplicated = result.duplicated(list(schema.key), keep="first").to_numpy()
            for row in np.flatnonzero(duplicated):
                key = ", ".join(f"{k}={result[k].iloc[row]}" for k in schema.key)
                faults.append((int(row), names.index(schema.key[-1]),
                               f"duplicate row for {key}"))
    if faults:
        faults.sort()
        lines = [f"{located(path, row + 2, names[col])}: {message}"
                 for row, col, message in faults[:MAX_FAULTS]]
        raise RecordError(lines, total=len(faults))
    return pd.DataFrame(typed)


def read_table(path: str | Path, schema: TableSchema | None = None) -> pd.DataFrame:
    """Read and validate a record TSV; the schema defaults to the one its name implies.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from protocols.records import TOUCHES, TouchRecord
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "sub-01_ses-01_task-fabric4afc_events.tsv"
    >>> touch = TouchRecord(onset=0.0, duration=1.5, agent="01", session="01", trial=1,
    ...                     object=0, source="live")
    >>> _ = write_table(p, [touch], TOUCHES)
    >>> read_table(p)["duration"].tolist()
    [1.5]
    """
    path = Path(path)
    schema = schema or schema_for_path(path)
    if not path.is_file():
        raise RecordError([f"{path}: no such file"])
    return parse_table(read_text_table(path), schema, path)


def read_text_table(path: Path, required: str | None = None) -> pd.DataFrame:
    """A TSV's cells as text (``object`` columns, nothing parsed), every row checked for its
    cell count; a one-line :class:`RecordError` naming the file and row otherwise.
    ``required``: a column the header must have."""
    try:
        lines = path.read_bytes().decode("utf-8").splitlines()
    except UnicodeDecodeError as exc:
        raise RecordError([f"{path}: not UTF-8 text (byte {exc.start})"]) from None
    if not lines or not lines[0].strip():
        raise RecordError([f"{located(path, 1)}: empty file; expected a header row"])
    header = lines[0].split("\t")
    if required is not None and required not in header:
        raise RecordError([f"{located(path, 1)}: no {required} column (BIDS)"])
    rows = []
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        cells = line.split("\t")
        if len(cells) != len(header):
            raise RecordError([f"{located(path, number)}: {len(cells)} cells, but the header "
                               f"has {len(header)} columns"])
        rows.append(cells)
    return pd.DataFrame(rows, columns=header, dtype=object)


MAX_SIDECAR_BYTES = 16 * 2**20
"""Largest JSON sidecar read (the suite writes a few kB)."""


def read_sidecar(path: str | Path) -> dict[str, Any]:
    """Read the JSON sidecar of a TSV (an empty dict if there is none)."""
    side = sidecar_path(path)
    if not side.exists():
        return {}
    if side.stat().st_size > MAX_SIDECAR_BYTES:
        raise RecordError([f"{side}: {side.stat().st_size} bytes, over the {MAX_SIDECAR_BYTES} "
                           "a JSON sidecar may be; refused unread"])
    try:
        data = json.loads(side.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise RecordError([f"{side}: not a valid JSON sidecar ({exc})"]) from None
    except RecursionError:  # [[[[...]]]]: deeper than Python's parser recurses
        raise RecordError([f"{side}: not a valid JSON sidecar (nested too deeply)"]) from None
    if not isinstance(data, dict):
        raise RecordError([f"{side}: a JSON sidecar must be an object"])
    return data


def sidecar_extras(sidecar: dict[str, Any], schema: TableSchema) -> dict[str, Any]:
    """The free keys of a sidecar: neither a column's description nor the provenance.

    Reads the layouts of this and of earlier versions (their column dictionary under
    ``Columns``), so a record rewritten from an old one keeps every key it had.
    """
    skip = {*schema.column_names, *dict(schema.bids_fields), PROVENANCE, FORMER_COLUMNS}
    return {key: value for key, value in sidecar.items() if key not in skip}


# --- writing ------------------------------------------------------------------------------

def _format_cell(value: Any, column: Column) -> str:
    if value is None or value is pd.NA or (isinstance(value, float) and np.isnan(value)):
        return MISSING
    if column.kind == "int":
        if isinstance(value, (float, np.floating)) and not float(value).is_integer():
            return repr(float(value))  # left for validation to reject
        return str(int(value))
    if column.kind == "float":
        return repr(float(value))  # shortest text that reads back to the same float
    return str(value)


def format_table(data: pd.DataFrame | Sequence[Any], schema: TableSchema) -> pd.DataFrame:
    """Turn records or a frame into the all-text frame that would be written."""
    frame = data if isinstance(data, pd.DataFrame) else records_to_frame(list(data), schema)
    missing = [n for n in schema.column_names if n not in frame.columns]
    if missing:
        raise RecordError([f"<memory>: cannot write a {schema.name} table without column(s) "
                           f"{', '.join(missing)}"])
    text = {}
    for column in schema.columns:
        values = frame[column.name].tolist()
        text[column.name] = [_format_cell(v, column) for v in values]
    return pd.DataFrame(text, columns=schema.column_names, dtype=object)


def _provenance(extra: dict[str, Any] | None) -> dict[str, Any]:
    from protocols import __version__

    info: dict[str, Any] = {"tool": "tart", "version": __version__,
                            "command": " ".join(["tart", *sys.argv[1:]])}
    info.update(extra or {})
    return info


def write_table(
    path: str | Path,
    data: pd.DataFrame | Sequence[Any],
    schema: TableSchema,
    provenance: dict[str, Any] | None = None,
    description: dict[str, Any] | None = None,
) -> Path:
    """Validate and write a record table with its JSON sidecar, both atomically.

    The sidecar is the table's BIDS data dictionary: the schema's BIDS fields
    (``TaskName``), one entry per column (``Description``, ``Levels``, ``Units``
    ..., from the schema), then
    ``Provenance`` (``provenance``: seed, protocol, ..., merged with the tool
    version and command line; values given win, so a rewrite can keep the
    original ones), then ``description``'s free keys (e.g. a design's balance
    report).
    """
    path = Path(path)
    text = format_table(data, schema)
    parse_table(text, schema, path)  # never write what could not be read back
    columns = {c.name: c.sidecar() for c in schema.columns}
    bids_fields = dict(schema.bids_fields)
    taken = {*columns, *bids_fields, PROVENANCE, FORMER_COLUMNS}
    clash = sorted(set(description or {}) & taken)
    if clash:
        raise ValueError(f"sidecar keys {clash} would hide a column's description")
    if schema.suffix == "events" and any(not isinstance(v, dict)
                                         for v in (description or {}).values()):
        raise ValueError("every key of an events sidecar must hold an object (BIDS reads "
                         "each as a column's description)")
    sidecar: dict[str, Any] = {**bids_fields, **columns,
                               PROVENANCE: _provenance(provenance), **(description or {})}
    atomic_write_text(sidecar_path(path),
                      json.dumps(sidecar, indent=2, ensure_ascii=False, default=str) + "\n")
    body = "\t".join(schema.column_names) + "\n"
    body += "".join("\t".join(row) + "\n" for row in text.itertuples(index=False, name=None))
    atomic_write_text(path, body)
    return path
