"""docs/analysis.md's limits at the largest study measured are what the benchmark renders.

``benchmarks/bench_analyze_scaling.py --write-docs`` writes the block between the
``bench_analyze_scaling:limits`` markers from ``benchmarks/results/analyze-scaling.tsv``;
this keeps the two equal, and checks the numbers it quotes against the results file
read here directly (not through the renderer).
"""

from __future__ import annotations

import statistics

import pytest

from benchmarks import bench_analyze_scaling as scaling
from benchmarks._tsv import read_rows


@pytest.fixture(scope="module")
def rows():
    return read_rows(scaling.RESULTS)


def test_the_limits_block_is_what_the_benchmark_renders(rows):
    assert scaling.doc_block() == scaling.render_limits(rows).strip("\n"), (
        "docs/analysis.md's limits differ from benchmarks/results/analyze-scaling.tsv: run "
        "PYTHONPATH=. python benchmarks/bench_analyze_scaling.py --render-only --write-docs")


def test_the_limits_quote_the_largest_size_of_the_results_file(rows):
    mine = [r for r in rows if r["checkout"] == "this"]
    largest = max(int(r["participants"]) for r in mine)
    assert largest >= 500
    full = [r for r in mine if int(r["participants"]) == largest and r["figures"] == "1"]
    wall = statistics.median(float(r["wall_s"]) for r in full)
    block = scaling.doc_block()
    assert f"At {largest} participants" in block
    assert f"**{wall:.1f} s** with figures" in block
    assert f"**{int(full[0]['report_bytes']) / 1e6:.1f} MB**" in block


def test_every_size_is_measured_with_and_without_figures(rows):
    mine = {(int(r["participants"]), r["figures"]) for r in rows if r["checkout"] == "this"}
    sizes = {n for n, _ in mine}
    assert set(scaling.SIZES) <= sizes
    assert all((n, f) in mine for n in sizes for f in ("0", "1"))


def test_the_exponent_fit_recovers_a_known_power():
    # time = 0.5 * n^1.3 exactly: the fit must return 1.3 over all sizes and each step
    cells = {(n, 1): {"wall_s": 0.5 * n ** 1.3} for n in (20, 50, 100, 200, 500)}
    fitted = scaling.exponents(cells, 1)
    assert fitted["all"] == pytest.approx(1.3, abs=1e-12)
    assert fitted["200-500"] == pytest.approx(1.3, abs=1e-12)
