"""docs/analysis.md's comparison of GLMM engines is what benchmarks/glmm_engines.py measured."""

from __future__ import annotations

from benchmarks._tsv import read_rows
from benchmarks.glmm_engines import DOC, END, RESULTS, START, render


def test_the_docs_block_is_the_results_rendering():
    block = DOC.read_text(encoding="utf-8").split(START, 1)[1].split(END, 1)[0]
    assert block == "\n" + render(read_rows(RESULTS))


def test_the_prose_ratios_are_the_results():
    rows = read_rows(RESULTS)
    vb = [float(r["lme4_se"]) / float(r["vb_sd"]) for r in rows]
    mode = [1 - float(r["map_sd"]) / float(r["lme4_se"]) for r in rows]
    assert (round(min(vb), 1), round(max(vb), 1)) == (2.6, 3.8)
    assert (round(100 * min(mode)), round(100 * max(mode))) == (21, 33)
    text = " ".join(DOC.read_text(encoding="utf-8").split())
    assert "SDs 2.6 to 3.8 times smaller" in text and "21 to 33 % smaller" in text
    # the suite's own fit is glmer's to the digits shown
    assert all(r["suite_estimate"] == r["lme4_estimate"] or
               abs(float(r["suite_estimate"]) - float(r["lme4_estimate"])) <= 1e-4 for r in rows)
    assert all(r["suite_se"] == r["lme4_se"] for r in rows)
