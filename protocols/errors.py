"""Typed exceptions shared by every part of the suite.

Every error a *user* can cause (a bad file, a bad option, an infeasible
design) derives from :class:`TartError`. The command line prints its message
as one line per fault and exits with status 2; anything else is a bug and
keeps its traceback.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

__all__ = [
    "DesignError",
    "ProtocolError",
    "RecordError",
    "TartError",
    "located",
]


class TartError(Exception):
    """Base class of every error caused by user input or a user's environment."""

    exit_code = 2


def located(path: str | Path | None, row: int | None = None, column: str | None = None) -> str:
    """Return ``file:row N: column 'c'`` for the parts that are known."""
    parts = [str(path) if path is not None else "<memory>"]
    if row is not None:
        parts.append(f"row {row}")
    if column is not None:
        parts.append(f"column '{column}'")
    return ": ".join(parts)


class RecordError(TartError):
    """A record file (TSV or its sidecar) is malformed.

    ``faults`` holds one line per fault, each naming the file, row and column.
    Rows are counted as lines of the file: the header is line 1, the first
    data row is row 2, so an editor's line number finds the fault.
    """

    def __init__(self, faults: Sequence[str], *, total: int | None = None):
        self.faults = list(faults)
        self.total = total if total is not None else len(self.faults)
        message = "\n".join(self.faults)
        if self.total > len(self.faults):
            message += f"\n... and {self.total - len(self.faults)} more faults"
        super().__init__(message)


class ProtocolError(TartError):
    """A protocol YAML file is malformed or inconsistent."""


class DesignError(TartError):
    """A study design cannot be built as asked (bad fabric set, infeasible constraints)."""
