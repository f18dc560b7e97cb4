"""The benchmarks' result files: fsynced TSV appends, whole-file rewrites, reading them back."""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path

from protocols import atomic_write_text


def append_rows(path: Path, fields: list[str], rows: list[dict]) -> None:
    """Append ``rows`` to the TSV at ``path`` (header first if new) and fsync before
    returning, so a benchmark stopped at any moment keeps every finished result."""
    new = not path.exists()
    if not new:
        with open(path, newline="", encoding="utf-8") as handle:
            header = handle.readline().rstrip("\r\n").split("\t")
        if header != list(fields):
            raise SystemExit(f"{path}: its columns ({', '.join(header)}) are not this "
                             f"benchmark's ({', '.join(fields)}); use another --work folder")
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fields, delimiter="\t")
        if new:
            writer.writeheader()
        writer.writerows(rows)
        handle.flush()
        os.fsync(handle.fileno())


def write_rows(path: Path, fields: list[str], rows: list[dict]) -> None:
    """Write a results file whole, atomically: a reader sees the old file or the new one."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fields, delimiter="\t", lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, buffer.getvalue())


def read_rows(path: Path) -> list[dict[str, str]]:
    """Every row of a TSV written by :func:`append_rows` (none if it does not exist)."""
    if not path.exists():
        return []
    with open(path, newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle, delimiter="\t"))
