"""The committed type I error of the mixed model with a site intercept (bench_site_alpha.py).

Nothing is simulated here: the benchmark fits two models to 400 null studies a
condition (minutes of CPU). These tests hold the committed results to the nominal α
(within Monte-Carlo error) and keep docs/analysis.md equal to what they render.
"""

from __future__ import annotations

import math

import pytest

from benchmarks import bench_site_alpha as bench
from benchmarks._tsv import read_rows


@pytest.fixture(scope="module")
def rows() -> list[dict[str, str]]:
    return read_rows(bench.RESULTS)


def test_every_condition_is_measured_with_and_without_the_site(rows):
    got = {(int(r["sites"]), int(r["per_site"]), float(r["site_sd"]), r["model"]) for r in rows}
    assert got == {(*c, m) for c in bench.CONDITIONS for m in ("with site", "without site")}
    for r in rows:
        rate, n_sim = float(r["rejected"]), int(r["n_sim"])
        assert n_sim >= 400
        assert float(r["mc_se"]) == pytest.approx(math.sqrt(rate * (1 - rate) / n_sim),
                                                  abs=1e-4)


def test_the_site_intercept_keeps_alpha_when_sites_differ(rows):
    for r in rows:
        if r["model"] != "with site":
            continue
        # 0.05 plus three standard errors of a rate of exactly 0.05 over these studies
        bound = 0.05 + 3 * math.sqrt(0.05 * 0.95 / int(r["n_sim"]))
        assert float(r["rejected"]) <= bound, r


def test_the_docs_block_is_what_the_benchmark_renders(rows):
    assert bench.doc_block() == bench.render_doc(rows), (
        "docs/analysis.md's site-alpha block differs from benchmarks/results/site-alpha.tsv: "
        "run PYTHONPATH=. python benchmarks/bench_site_alpha.py --render-only --write-docs")
    for r in rows:
        shown = f"{100 * float(r['rejected']):.1f} % ± {100 * float(r['mc_se']):.1f}"
        assert shown in bench.doc_block()
