"""The report's LaTeX tables compile in a paper: ``pdflatex`` with nothing but ``booktabs``.

The LaTeX below is written by hand from LaTeX's own rules (the LaTeX Companion's list of
special characters; OT1 prints ``< > |`` as ``¡ ¿ —``; ``\\\\`` and booktabs' rules read a
``[`` that follows them as an optional argument). The compile tests run where TeX Live is
installed (``.ci/run`` installs it) and are skipped with the reason elsewhere.
"""

from __future__ import annotations

import subprocess
import unicodedata
from pathlib import Path

import pandas as pd
import pytest

from analysis.report import build_report, write_report
from analysis.report.latex import SYMBOLS, latex_escape, needs, to_latex
from analysis.report.sections import load_sections
from tests.analysis.latex_tools import (
    ENCODINGS,
    NO_PDFLATEX,
    PDFFONTS,
    PDFLATEX,
    PDFTOTEXT,
    compile_tables,
    has_latex_file,
    pdf_fonts,
)

needs_pdflatex = pytest.mark.skipif(PDFLATEX is None, reason=NO_PDFLATEX)

# (cell, its LaTeX, what the typeset PDF reads back as, spaces left out)
SPECIAL = [
    ("a_b", r"a\_b", "a_b"),
    ("R&D", r"R\&D", "R&D"),
    ("#1", r"\#1", "#1"),
    ("50%", r"50\%", "50%"),
    ("~x", r"\textasciitilde{}x", "~x"),
    ("x^2", r"x\textasciicircum{}2", "x^2"),
    ("C:\\dir", r"C:\textbackslash{}dir", "C:\\dir"),
    ("{a}", r"\{a\}", "{a}"),
    ("$5", r"$\$$5", "$5"),  # text-mode \$ is a TS1 glyph (see the last test)
    ("[0.1, 0.2]", "{[}0.1, 0.2{]}", "[0.1,0.2]"),
    ("*", "{}*", "*"),
    ("p < 0.05 > q | r", r"p $<$ 0.05 $>$ q $\vert$ r", "p<0.05>q|r"),
    ("χ² (cc)", r"$\chi^{2}$ (cc)", "χ2(cc)"),
    ("≥ 1", r"$\geq$ 1", "≥1"),
    ("≤ 9", r"$\leq$ 9", "≤9"),
    ("−0.5", r"$-$0.5", "−0.5"),
    ("−∞", r"$-\infty$", "−∞"),
    ("90.00% ± 15.24%", r"90.00\% $\pm$ 15.24\%", "90.00%±15.24%"),
    ("Strategy × strategy", r"Strategy $\times$ strategy", "Strategy×strategy"),
    ("α = 0.05", r"$\alpha$ = 0.05", "α=0.05"),
    ("Jensen–Shannon", "Jensen--Shannon", "Jensen–Shannon"),
    ("–", "--", "–"),
    ("a — b", "a --- b", "a—b"),
    ("a--b", "a-{}-b", "a--b"),  # two hyphens, not the en dash `--` makes
    ("–-1", "--{}-1", "–-1"),  # (a hyphen ending a line pdftotext would join to the next)
    ("R² H₀", "R$^{2}$ H$_{0}$", "R2H0"),
    ("x¹²", "x$^{12}$", "x12"),
    ("Jäger naïve", r'J\"{a}ger na\"{\i}ve', "Jägernaïve"),
    ("1.2 → 3 ≈ 3", r"1.2 $\rightarrow$ 3 $\approx$ 3", "1.2→3≈3"),
    ("two\nlines\ttab", "two lines tab", "twolinestab"),
]


@pytest.mark.parametrize(("cell", "latex", "_"), SPECIAL, ids=[s[0] for s in SPECIAL])
def test_each_special_character_is_written_as_latex(cell, latex, _):
    assert latex_escape(cell) == latex


def test_a_table_of_every_special_character_by_hand():
    frame = pd.DataFrame({"Mean over rounds ≥ 1 [95 % CI]": ["0.880 [0.825, 0.935]", None],
                          "χ² p": ["< 1e-300", "0.23"]},
                         index=pd.Index(["a_b", "[x]"], name="#&"))
    assert to_latex(frame, index=True, caption="First\nsecond ≥ line") == (
        "% needs \\usepackage{booktabs}\n"
        "% First second ≥ line\n"
        "\\begin{tabular}{lll}\n"
        "\\toprule\n"
        "\\#\\& & Mean over rounds $\\geq$ 1 {[}95 \\% CI{]} & $\\chi^{2}$ p \\\\\n"
        "\\midrule\n"
        "a\\_b & 0.880 {[}0.825, 0.935{]} & $<$ 1e-300 \\\\\n"
        "{[}x{]} & -- & 0.23 \\\\\n"
        "\\bottomrule\n"
        "\\end{tabular}\n")


def test_a_character_with_no_latex_is_kept_and_named_in_the_first_line():
    tex = to_latex(pd.DataFrame({"fabric": ["羊毛"], "n": ["≥ 3"]}))
    first = tex.splitlines()[0]
    assert first.startswith("% needs \\usepackage{booktabs}, and for ")
    assert "羊 (U+7F8A)" in first and "毛 (U+6BDB)" in first and "lualatex" in first
    assert "羊毛 & $\\geq$ 3 \\\\" in tex
    assert needs("χ² ≥ −∞ ± × α ä") == []


def _special_table(folder: Path) -> Path:
    folder.mkdir(parents=True)
    path = folder / "special.tex"
    path.write_text(to_latex(pd.DataFrame({"cell": [c for c, _, _ in SPECIAL]})),
                    encoding="utf-8")
    return path


@needs_pdflatex
@pytest.mark.parametrize("encoding", list(ENCODINGS))
def test_the_special_table_compiles_and_reads_back_as_written(encoding, tmp_path):
    if encoding == "T1" and not has_latex_file("lmodern.sty"):
        pytest.skip("no Latin Modern (lmodern.sty) for the T1 encoding")
    errors, pages, pdf = compile_tables([_special_table(tmp_path / "t")], tmp_path / "c",
                                        ENCODINGS[encoding])
    assert errors == {} and pages == 1
    if PDFFONTS is not None:
        assert [f["name"] for f in pdf_fonts(pdf) if f["type"] == "Type 3"] == []
    if encoding != "T1" or PDFTOTEXT is None:
        return  # OT1 draws `_` as a rule: only T1's glyphs read back one for one
    text = subprocess.run([PDFTOTEXT, str(pdf), "-"], capture_output=True, text=True,
                          check=True).stdout
    lines = ["".join(unicodedata.normalize("NFC", line).split()) for line in text.splitlines()]
    got = [line for line in lines if line and line != "cell"]
    assert got[:len(SPECIAL)] == [typeset for _, _, typeset in SPECIAL]


@needs_pdflatex
@pytest.mark.slow
def test_every_table_of_a_full_report_compiles(full_records, tmp_path, record_property):
    report = build_report(full_records)
    assert {s.title for s in report.sections} == {s.title for s in load_sections()}
    write_report(report, tmp_path / "report", figures=False)
    tables = sorted((tmp_path / "report" / "tables").glob("*.tex"))
    expected = {"table2_accuracy", "table1_configurations", "accuracy_participants",
                "touch_sources", "touches_per_trial_simulated", "js_inter_simulated",
                "entropy_area", "entropy_differences", "stats_mcnemar", "stats_friedman",
                "classify_final", "press_forces"}
    assert expected <= {t.stem for t in tables}
    compiled = {}
    for encoding, preamble in ENCODINGS.items():
        if encoding == "T1" and not has_latex_file("lmodern.sty"):
            continue
        errors, pages, pdf = compile_tables(tables, tmp_path / encoding, preamble)
        assert errors == {}, f"{encoding}: {errors}"
        assert pages == len(tables)
        if PDFFONTS is not None:  # a journal's checker (IEEE PDF eXpress) refuses Type 3
            fonts = pdf_fonts(pdf)
            assert fonts and all(f["emb"] == "yes" and f["type"] != "Type 3" for f in fonts)
        compiled[encoding] = pages
    summary = ("LaTeX tables of a full report compiled with pdflatex: "
               + ", ".join(f"{n} ({enc})" for enc, n in compiled.items()))
    print(summary)
    record_property("ci_summary", summary)


@needs_pdflatex
@pytest.mark.parametrize("encoding", list(ENCODINGS))
def test_every_symbol_the_writer_knows_compiles_without_bitmap_fonts(encoding, tmp_path):
    # a symbol whose LaTeX is a TS1 (textcomp) glyph, such as text-mode \$ or \S, compiles
    # but is drawn from a Type 3 bitmap where the TS1 fonts have no Type 1 version
    if encoding == "T1" and not has_latex_file("lmodern.sty"):
        pytest.skip("no Latin Modern (lmodern.sty) for the T1 encoding")
    accented = "äéèêëñçåčōŭőżÄÉÖÜ"
    cells = [f"a{ch}b" for ch in [*SYMBOLS, *accented]]
    path = tmp_path / "symbols.tex"
    path.write_text(to_latex(pd.DataFrame({"cell": cells})), encoding="utf-8")
    assert path.read_text(encoding="utf-8").isascii()
    errors, pages, pdf = compile_tables([path], tmp_path / "c", ENCODINGS[encoding])
    assert errors == {} and pages >= 1
    if PDFFONTS is not None:
        assert [f["name"] for f in pdf_fonts(pdf) if f["type"] == "Type 3"] == []
