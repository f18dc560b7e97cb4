"""Which fabrics a study uses: a fabric catalogue, a confusion matrix, the k most confused.

The paper chose its 8 of 25 fabrics as those its network confused most.
:func:`select_confused_fabrics` repeats that from a confusion matrix (the
analysis writes one: rows = reference fabric, columns = chosen fabric).
"""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from protocols import DesignError
from protocols.safe_yaml import YAMLLimitError, load_yaml

__all__ = ["MAX_TABLE_BYTES", "read_catalogue", "read_confusion", "select_confused_fabrics"]

_FABRIC = re.compile(r"[A-Za-z0-9]+")


def _check_id(value: str, where: str) -> str:
    value = str(value).strip()
    if not _FABRIC.fullmatch(value):
        raise DesignError(f"{where}: fabric id {value!r} must be letters and digits only")
    return value


MAX_TABLE_BYTES = 16 * 2**20
"""Largest catalogue or confusion matrix read: 16 MiB is a matrix of some 2,000 fabrics."""


def _read_text(path: Path, encoding: str) -> str:
    size = path.stat().st_size
    if size > MAX_TABLE_BYTES:
        raise DesignError(f"{path}: {size} bytes, over the {MAX_TABLE_BYTES} a fabric table "
                          "may be; refused unread")
    try:
        return path.read_text(encoding=encoding)
    except (OSError, UnicodeDecodeError) as exc:
        raise DesignError(f"{path}: cannot read ({exc})") from None


def read_catalogue(path: str | Path) -> list[str]:
    """Fabric ids of a catalogue file, in file order.

    Accepted forms: a TSV/CSV with a ``fabric`` (or ``id``) column; a YAML file
    with a list ``fabrics:`` of ids or of mappings with an ``id``; a text file
    with one id per line (``#`` starts a comment).
    """
    path = Path(path)
    if not path.is_file():
        raise DesignError(f"{path}: no such catalogue file")
    text = _read_text(path, "utf-8")
    ids: list[tuple[str, str]] = []  # (id, where)
    if path.suffix in (".yaml", ".yml"):
        try:
            data = load_yaml(text)
        except YAMLLimitError as exc:
            raise DesignError(f"{path}: {exc}; refused unread") from None
        except yaml.YAMLError as exc:
            raise DesignError(f"{path}: not valid YAML ({exc})") from None
        items = data.get("fabrics") if isinstance(data, dict) else None
        if not isinstance(items, list):
            raise DesignError(f"{path}: expected a list under the key 'fabrics'")
        for i, item in enumerate(items):
            value = item.get("id") if isinstance(item, dict) else item
            if value is None:
                raise DesignError(f"{path}: fabrics[{i}]: has no 'id'")
            ids.append((str(value), f"{path}: fabrics[{i}]"))
    elif path.suffix in (".tsv", ".csv"):
        reader = csv.DictReader(text.splitlines(), delimiter="\t" if path.suffix == ".tsv" else ",")
        try:
            header = reader.fieldnames or []
            column = "fabric" if "fabric" in header else "id" if "id" in header else None
            if column is None:
                raise DesignError(f"{path}: row 1: needs a 'fabric' or 'id' column (has "
                                  f"{', '.join(header) or 'none'})")
            for number, row in enumerate(reader, start=2):
                ids.append((row[column] or "", f"{path}: row {number}: column '{column}'"))
        except csv.Error as exc:  # a cell over csv's field limit (128 kB)
            raise DesignError(f"{path}: row {reader.line_num}: {exc}") from None
    else:
        for number, line in enumerate(text.splitlines(), start=1):
            line = line.split("#", 1)[0].strip()
            if line:
                ids.append((line, f"{path}: line {number}"))
    seen: dict[str, str] = {}
    for value, where in ids:
        fabric = _check_id(value, where)
        if fabric in seen:
            raise DesignError(f"{where}: fabric {fabric} is listed twice (first at {seen[fabric]})")
        seen[fabric] = where
    if not seen:
        raise DesignError(f"{path}: the catalogue lists no fabrics")
    return list(seen)


def read_confusion(path: str | Path) -> pd.DataFrame:
    """Read a confusion matrix: a first column of reference fabrics, one column per
    chosen fabric, non-negative counts. Returns a square float frame (rows = columns).

    TSV or CSV (``tart analyze`` writes ``tables/confusion_<group>.csv``): a
    ``.csv`` file, or a file whose header row has commas and no tab, is read as CSV.
    """
    path = Path(path)
    if not path.is_file():
        raise DesignError(f"{path}: no such confusion matrix file")
    text = _read_text(path, "utf-8-sig")
    first = next((line for line in text.splitlines() if line.strip()), "")
    delimiter = "," if path.suffix.lower() == ".csv" or ("\t" not in first
                                                        and "," in first) else "\t"
    reader = csv.reader(text.splitlines(), delimiter=delimiter)
    try:
        lines = [row for row in reader if any(cell.strip() for cell in row)]
    except csv.Error as exc:  # a cell over csv's field limit (128 kB)
        raise DesignError(f"{path}: row {reader.line_num}: {exc}") from None
    if len(lines) < 2:
        raise DesignError(f"{path}: a confusion matrix needs a header row and data rows")
    header = [h.strip() for h in lines[0]]
    columns = [_check_id(h, f"{path}: row 1: column {i + 2}") for i, h in enumerate(header[1:])]
    if len(set(columns)) != len(columns):
        raise DesignError(f"{path}: row 1: a fabric appears twice among the columns")
    rows, values = [], []
    for number, cells in enumerate(lines[1:], start=2):
        if len(cells) != len(header):
            raise DesignError(f"{path}: row {number}: {len(cells)} cells, the header has "
                              f"{len(header)}")
        rows.append(_check_id(cells[0], f"{path}: row {number}: column '{header[0]}'"))
        row = []
        for column, cell in zip(columns, cells[1:], strict=True):
            try:
                value = float(cell)
            except ValueError:
                value = float("nan")
            if not np.isfinite(value) or value < 0:
                raise DesignError(f"{path}: row {number}: column '{column}': {cell!r} is not a "
                                  "non-negative count")
            row.append(value)
        values.append(row)
    if len(set(rows)) != len(rows):
        raise DesignError(f"{path}: a reference fabric has two rows")
    if set(rows) != set(columns):
        only_rows = sorted(set(rows) - set(columns))
        only_cols = sorted(set(columns) - set(rows))
        raise DesignError(f"{path}: rows and columns must name the same fabrics "
                          f"(only in rows: {only_rows or 'none'}; only in columns: "
                          f"{only_cols or 'none'})")
    frame = pd.DataFrame(values, index=rows, columns=columns)
    frame = frame.loc[rows, rows]
    empty = [f for f in rows if frame.loc[f].sum() == 0]
    if empty:
        raise DesignError(f"{path}: reference fabric {empty[0]} has no counts")
    return frame


def select_confused_fabrics(
    confusion: pd.DataFrame, k: int, catalogue: list[str] | None = None,
    method: str = "pairwise",
) -> list[str]:
    """Choose the ``k`` fabrics that are most confused.

    Parameters
    ----------
    confusion : DataFrame
        Square counts, rows = reference fabric, columns = chosen fabric.
    k : int
        How many fabrics to keep (at least 4).
    catalogue : list of str, optional
        Restrict the choice to these fabrics (all must be in the matrix).
    method : {"pairwise", "per-fabric"}
        ``pairwise`` (default) maximises the confusion *within* the chosen set:
        with row-normalised rates ``R``, the sum of ``R[i, j] + R[j, i]`` over
        chosen pairs, found greedily (best pair first, then the fabric adding
        most) and improved by single exchanges until none helps. That is what
        makes a 4AFC trial among the chosen fabrics hard. ``per-fabric`` keeps
        the ``k`` fabrics with the lowest diagonal rate (most often mistaken
        for anything).

    Returns
    -------
    list of str
        The chosen ids, in catalogue (or matrix) order.

    Examples
    --------
    >>> m = pd.DataFrame([[8, 2, 0, 0, 0], [2, 8, 0, 0, 0], [0, 0, 10, 0, 0],
    ...                   [0, 0, 0, 7, 3], [0, 0, 0, 3, 7]],
    ...                  index=list("ABCDE"), columns=list("ABCDE"))
    >>> select_confused_fabrics(m, 4)
    ['A', 'B', 'D', 'E']
    """
    names = list(confusion.index)
    if catalogue is not None:
        unknown = [f for f in catalogue if f not in names]
        if unknown:
            raise DesignError(f"catalogue fabric {unknown[0]} is not in the confusion matrix")
        names = list(catalogue)
    if k < 4:
        raise DesignError(f"k is {k}; a 4AFC trial needs at least 4 fabrics")
    if k > len(names):
        raise DesignError(f"cannot choose {k} fabrics from {len(names)}")
    counts = confusion.loc[names, names].to_numpy(dtype=float)
    rates = counts / counts.sum(axis=1, keepdims=True)
    if method == "per-fabric":
        order = np.argsort(np.diag(rates), kind="stable")[:k]
        return [names[i] for i in sorted(order)]
    if method != "pairwise":
        raise DesignError(f"unknown selection method {method!r} (pairwise, per-fabric)")
    pair = rates + rates.T
    np.fill_diagonal(pair, 0.0)
    first = np.unravel_index(np.argmax(pair), pair.shape)
    chosen = sorted({int(first[0]), int(first[1])})
    while len(chosen) < k:
        gain = pair[:, chosen].sum(axis=1)
        gain[chosen] = -np.inf
        chosen.append(int(np.argmax(gain)))
    improved = True
    while improved:
        improved = False
        for i_out in list(chosen):
            rest = [c for c in chosen if c != i_out]
            gains = pair[:, rest].sum(axis=1)
            gains[chosen] = -np.inf
            best = int(np.argmax(gains))
            if gains[best] > pair[i_out, rest].sum() + 1e-12:
                chosen = [*rest, best]
                improved = True
                break
    return [names[i] for i in sorted(chosen)]
