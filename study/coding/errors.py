"""The error of a video coding that cannot be imported: located lines, at most 20 of them.

A coding with one systematic mistake (two tiers that overlap, a wrong
offset) can produce a fault for every one of its events; a thousand lines
hide the cause. :class:`CodingError` keeps every fault in ``faults_all`` but
shows the first :data:`MAX_LINES`, then ``… and N more``.
"""

from __future__ import annotations

from collections.abc import Sequence

from protocols import RecordError

__all__ = ["MAX_LINES", "CodingError"]

MAX_LINES = 20


class CodingError(RecordError):
    """A video coding cannot be imported; one located line per fault, at most 20 shown.

    Parameters
    ----------
    faults : sequence of str
        One located line per fault (file, row or tier, what is wrong).
    total : int, optional
        How many faults there are in all (default: ``len(faults)``).

    Attributes
    ----------
    faults : list of str
        The lines shown (at most :data:`MAX_LINES`).
    faults_all : list of str
        Every fault given.
    total : int
        How many faults there are in all.
    """

    def __init__(self, faults: Sequence[str], *, total: int | None = None):
        every = list(faults)
        total = len(every) if total is None else total
        shown = every[:MAX_LINES]
        self.faults_all = every
        self.faults = shown
        self.total = total
        message = "\n".join(shown)
        if total > len(shown):
            message += f"\n… and {total - len(shown)} more"
        Exception.__init__(self, message)
