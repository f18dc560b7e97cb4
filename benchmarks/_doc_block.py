"""The text between two markers of a docs page: what a benchmark writes there, and reads back
for the test that keeps the page equal to its results."""

from __future__ import annotations

from pathlib import Path


def read_block(page: Path, markers: tuple[str, str], text: str | None = None) -> str:
    """What ``page`` (or ``text``) holds between ``markers``, without the newlines around it."""
    text = page.read_text(encoding="utf-8") if text is None else text
    start, end = markers
    return text[text.index(start) + len(start):text.index(end)].strip("\n")


def write_block(page: Path, markers: tuple[str, str], block: str) -> bool:
    """Put ``block`` between ``markers`` in ``page`` (atomically); True where it changed."""
    from protocols import atomic_write_text

    text = page.read_text(encoding="utf-8")
    start, end = markers
    a, b = text.index(start) + len(start), text.index(end)
    new = text[:a] + "\n" + block.strip("\n") + "\n" + text[b:]
    if new != text:
        atomic_write_text(page, new)
    return new != text
