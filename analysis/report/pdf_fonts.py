"""Embedding a figure's fonts in its PDF without subsetting tables a PDF never reads.

matplotlib writes a PDF's text in TrueType (Type 42) subsets that fontTools cuts from
the font file. For DejaVu Sans, most of that time goes into pruning the font's
OpenType layout tables (GSUB, GPOS, GDEF, MATH: about 0.14 s a subset, where the
glyphs alone take 0.03 s), yet a PDF draws glyphs by index at positions the text's
layout already fixed, so those tables are dead weight in it. :func:`lean_pdf_fonts`
makes matplotlib subset a copy of each font file without them: the same glyphs at
the same indices, so the same outlines on the page, and a smaller file.

The copy is written once per process and font, into a temporary folder removed at
exit. Fonts in a collection (``.ttc``) and any font the copy cannot be made of are
subset as matplotlib would.
"""

from __future__ import annotations

import atexit
import functools
import hashlib
import shutil
import tempfile
from pathlib import Path

__all__ = ["LAYOUT_TABLES", "lean_pdf_fonts"]

LAYOUT_TABLES = ("GSUB", "GPOS", "GDEF", "BASE", "JSTF", "MATH")
"""OpenType tables for laying text out, which a PDF's embedded font does not use."""

_FOLDER: list[Path] = []


def _folder() -> Path:
    if not _FOLDER:
        folder = Path(tempfile.mkdtemp(prefix="tart-fonts-"))
        atexit.register(shutil.rmtree, folder, True)
        _FOLDER.append(folder)
    return _FOLDER[0]


@functools.cache
def lean_copy(path: str) -> str | None:
    """A copy of the TrueType font at ``path`` without :data:`LAYOUT_TABLES`, or None.

    None when the file is a collection or has none of those tables (nothing to gain),
    or when fontTools cannot read it.

    Examples
    --------
    >>> from fontTools.ttLib import TTFont
    >>> from matplotlib import font_manager
    >>> full = str(font_manager.findfont("DejaVu Sans"))
    >>> lean = lean_copy(full)
    >>> "GSUB" in TTFont(full), "GSUB" in TTFont(lean)
    (True, False)
    >>> TTFont(lean).getGlyphOrder() == TTFont(full).getGlyphOrder()  # same glyphs, same indices
    True
    """
    if not path.lower().endswith((".ttf", ".otf")):
        return None
    from fontTools.ttLib import TTFont, TTLibError

    try:
        font = TTFont(path, lazy=True, recalcTimestamp=False)  # keep head.modified: same bytes
        present = [tag for tag in LAYOUT_TABLES if tag in font]
        if not present:
            return None
        for tag in present:
            del font[tag]
        digest = hashlib.sha1(path.encode("utf-8")).hexdigest()[:12]
        target = _folder() / f"{digest}-{Path(path).name}"
        font.save(target)
    except (OSError, TTLibError, AssertionError):
        return None
    return str(target)


def lean_pdf_fonts() -> None:
    """Make matplotlib's PDF backend subset fonts from their :func:`lean_copy`.

    Idempotent. Where matplotlib's font-subsetting function is not where this module
    expects it (another matplotlib), nothing changes.
    """
    try:
        from matplotlib.backends import _backend_pdf_ps as pdf_ps
    except ImportError:
        return
    original = getattr(pdf_ps, "get_glyphs_subset", None)
    if original is None or getattr(original, "_tart_lean", False):
        return

    @functools.wraps(original)
    def get_glyphs_subset(fontfile, glyphs):
        lean = lean_copy(str(fontfile))
        if lean is not None:
            face_index = getattr(fontfile, "face_index", None)
            fontfile = lean if face_index is None else type(fontfile)(lean, face_index)
        return original(fontfile, glyphs)

    get_glyphs_subset._tart_lean = True
    pdf_ps.get_glyphs_subset = get_glyphs_subset
