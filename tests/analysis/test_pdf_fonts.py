"""A PDF's fonts subset from a copy without layout tables: the same glyphs, faster."""

from __future__ import annotations

import inspect
from collections import Counter
from contextlib import contextmanager

import matplotlib
import pytest
from matplotlib import font_manager
from matplotlib.backends import _backend_pdf_ps as pdf_ps
from matplotlib.ft2font import FT2Font

from analysis.figures import save_figure
from analysis.report import Plot, build_report, write_report
from analysis.report.pdf_fonts import LAYOUT_TABLES, lean_copy, lean_pdf_fonts
from tests.analysis.latex_tools import NO_PDFFONTS, PDFFONTS, pdf_fonts

TEXT = "Accuracy ± 95 % CI – Variance, Entropy; fabric F01…F09 (n = 320)"


@contextmanager
def _subset(function, path: str, text: str):
    """Call matplotlib's subsetting function as this matplotlib spells it; yield the font."""
    if "glyphs" in inspect.signature(function).parameters:  # matplotlib >= 3.11: glyph ids
        ft = FT2Font(path)
        result = function(font_manager.FontPath(path, 0), {ft.get_char_index(ord(c))
                                                             for c in text})
    else:
        result = function(path, text)
    if hasattr(result, "__enter__"):
        with result as entered:
            yield getattr(entered, "font", entered)
    else:
        yield result


def _outlines(font) -> dict[str, tuple]:
    glyf, hmtx = font["glyf"], font["hmtx"]
    return {name: (tuple(map(tuple, glyf[name].getCoordinates(glyf)[0])), hmtx[name])
            for name in font.getGlyphOrder()}


def test_the_lean_subset_has_the_same_glyphs_without_the_layout_tables():
    path = str(font_manager.findfont("DejaVu Sans"))
    lean_pdf_fonts()
    lean_pdf_fonts()  # idempotent: wrapped once
    patched = pdf_ps.get_glyphs_subset
    original = patched.__wrapped__
    assert not hasattr(original, "__wrapped__")
    with _subset(original, path, TEXT) as plain, _subset(patched, path, TEXT) as lean:
        assert {"GSUB", "GPOS"} <= set(plain.keys())  # DejaVu Sans has them: a real test
        assert not set(LAYOUT_TABLES) & set(lean.keys())
        # every glyph of the text, with its outline and advance; the full font's subset
        # also holds what its substitutions could reach (e.g. large-bracket pieces),
        # which no glyph index of the laid-out text names
        ft = FT2Font(path)
        wanted = {ft.get_glyph_name(ft.get_char_index(ord(c))) for c in TEXT}
        assert wanted <= set(lean.getGlyphOrder()) <= set(plain.getGlyphOrder())
        kept, full = _outlines(lean), _outlines(plain)
        assert kept == {name: full[name] for name in kept}
        assert lean["cmap"].getBestCmap() == {
            c: n for c, n in plain["cmap"].getBestCmap().items() if n in kept}


def test_the_lean_copy_keeps_the_fonts_timestamp_so_a_pdf_is_the_same_bytes_every_run():
    # fontTools stamps a saved font's head.modified with the time of saving unless told
    # not to; the subset in every PDF carries that table, so each process's report had
    # other PDF bytes than the last one's (same records, same figures)
    from fontTools.ttLib import TTFont

    full = str(font_manager.findfont("DejaVu Sans"))
    lean = lean_copy(full)
    assert lean is not None
    assert TTFont(lean)["head"].modified == TTFont(full)["head"].modified


def test_a_collection_or_a_font_without_layout_tables_is_left_alone(tmp_path):
    path = lean_copy(str(font_manager.findfont("DejaVu Sans")))
    assert path is not None
    assert lean_copy(path) is None  # nothing left to remove
    assert lean_copy(str(tmp_path / "fonts.ttc")) is None
    (tmp_path / "broken.ttf").write_bytes(b"not a font")
    assert lean_copy(str(tmp_path / "broken.ttf")) is None


def test_a_saved_figure_embeds_its_font_in_the_pdf(tmp_path):
    from matplotlib.figure import Figure

    lean_pdf_fonts()
    fig = Figure(figsize=(3, 2))
    fig.subplots().set_title(TEXT)
    _, pdf = save_figure(fig, tmp_path / "figure")
    data = pdf.read_bytes()
    assert data.startswith(b"%PDF") and b"/FontFile2" in data  # TrueType, embedded
    assert b"DejaVuSans" in data and matplotlib.rcParams["pdf.fonttype"] in (3, 42)


needs_pdffonts = pytest.mark.skipif(PDFFONTS is None, reason=NO_PDFFONTS)


def _bitmap_or_missing(pdf) -> list[str]:
    """The fonts of ``pdf`` a journal's checker flags: Type 3 (bitmaps or outlines drawn as
    PDF procedures) or not embedded."""
    return [f"{f['name']} ({f['type']}, embedded: {f['emb']})" for f in pdf_fonts(pdf)
            if f["type"] == "Type 3" or f["emb"] != "yes"]


@needs_pdffonts
def test_the_check_sees_a_type3_font(tmp_path):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(2, 1))
    fig.subplots().set_title("Type 3")
    with matplotlib.rc_context({"pdf.fonttype": 3}):  # what matplotlib writes by default
        fig.savefig(tmp_path / "type3.pdf")
    assert [f["type"] for f in pdf_fonts(tmp_path / "type3.pdf")] == ["Type 3"]
    assert len(_bitmap_or_missing(tmp_path / "type3.pdf")) == 1


@needs_pdffonts
@pytest.mark.slow
def test_every_figure_of_a_full_report_embeds_type42_fonts(full_records, tmp_path,
                                                          record_property):
    out = tmp_path / "report"
    report = build_report(full_records)
    write_report(report, out)
    plots = {item.name for s in report.sections for item in s.items if isinstance(item, Plot)}
    pdfs = sorted((out / "figures").glob("*.pdf"))
    assert {p.stem for p in pdfs} == plots and len(plots) >= 10
    fonts = {pdf.stem: pdf_fonts(pdf) for pdf in pdfs}
    assert all(fonts.values())  # every figure has text, so the check below checks something
    flagged = {name: bad for name, bad in ((p.stem, _bitmap_or_missing(p)) for p in pdfs)
               if bad}
    assert flagged == {}
    assert all(f["uni"] == "yes" for listed in fonts.values() for f in listed)  # copyable text
    types = Counter(f["type"] for listed in fonts.values() for f in listed)
    assert set(types) <= {"TrueType", "CID TrueType"}  # pdf.fonttype 42
    summary = (f"figure PDFs of a full report checked with pdffonts: {len(pdfs)}, fonts "
               + ", ".join(f"{n} {t}" for t, n in sorted(types.items())) + ", no Type 3")
    print(summary)
    record_property("ci_summary", summary)


if __name__ == "__main__":  # pragma: no cover
    pytest.main([__file__])
