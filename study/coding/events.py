"""One coded event of a video coding, in media time, with the place it came from."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["NO_FOCAL_SUBJECT", "CodedEvent", "subject_name"]

NO_FOCAL_SUBJECT = "No focal subject"
"""BORIS's name of the subject of events coded without one (an empty Subject cell)."""


def subject_name(cell: str | None) -> str:
    """BORIS's subject of a cell: an empty cell is ``No focal subject``.

    BORIS's tabular export writes the no-focal subject as an empty Subject
    cell; its aggregated export writes ``No focal subject``. Both are one
    subject here.

    >>> subject_name(""), subject_name("No focal subject"), subject_name(" P01 ")
    ('No focal subject', 'No focal subject', 'P01')
    """
    text = (cell or "").strip()
    return text or NO_FOCAL_SUBJECT


@dataclass(frozen=True)
class CodedEvent:
    """One coded event: a state (start and stop) or a point (``stop`` is ``None``).

    Attributes
    ----------
    code : str
        The behaviour (BORIS), the annotation value (ELAN) or the object (CSV).
    start, stop : float
        Media time in seconds (plain CSV: seconds from the trial's start).
    where : str
        ``"file: row 12"`` or ``"file: tier 'touch' at 1.200 s"``, for messages.
    subject : str, optional
        BORIS subject (empty cells read as ``No focal subject``), ELAN participant.
    trial : int, optional
        The plain CSV's trial column.
    modifiers : tuple of str
        BORIS modifiers, one per modifier set (``""`` where none was chosen).
    tier : str, optional
        The ELAN tier.
    observation : str, optional
        The BORIS observation id.
    """

    code: str
    start: float
    stop: float | None
    where: str
    subject: str | None = None
    trial: int | None = None
    modifiers: tuple[str, ...] = ()
    tier: str | None = None
    observation: str | None = None

    def span(self) -> str:
        """``"1.200-2.450 s"`` (a state) or ``"1.200 s"`` (a point)."""
        if self.stop is None:
            return f"{self.start:.3f} s"
        return f"{self.start:.3f}-{self.stop:.3f} s"
