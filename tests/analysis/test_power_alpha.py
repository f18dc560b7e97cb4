"""The committed type I error and power of every human-robot test (benchmarks/bench_power_alpha.py).

Nothing is simulated here: the benchmark fits the mixed model to 2,000 studies a size
and condition (minutes of CPU), and ``tests/analysis/test_power.py`` runs a smaller
check of the same functions. These tests hold the committed results to the issue's
bounds and to what ``tart power`` reports.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from benchmarks._tsv import read_rows

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "benchmarks" / "results"


@pytest.fixture(scope="module")
def rows() -> list[dict[str, str]]:
    return read_rows(RESULTS / "power-alpha.tsv")


def test_every_test_keeps_alpha_at_the_null_with_layouts_alike_and_differing(rows):
    null = [r for r in rows if r["condition"] in ("null", "null-layouts")]
    # 2 conditions x 3 sizes x 4 tests, each of at least 2000 studies
    assert {(r["condition"], int(r["n_participants"]), r["test"]) for r in null} == {
        (c, n, t) for c in ("null", "null-layouts") for n in (6, 10, 20)
        for t in ("mixed", "ttest", "wilcoxon", "mcnemar")}
    for r in null:
        assert int(r["n_sim"]) >= 2000
        assert float(r["robot"]) == 0.669
        rate, n_sim = float(r["rejected"]), int(r["n_sim"])
        assert float(r["mc_se"]) == pytest.approx(math.sqrt(rate * (1 - rate) / n_sim))
        assert rate <= 0.065, r
    assert {float(r["layout_sd"]) for r in null if r["condition"] == "null-layouts"} == {0.8}


def test_the_power_against_variance_is_what_tart_power_reports(rows):
    power = {(int(r["n_participants"]), r["test"]): r for r in rows if r["condition"] == "power"}
    assert set(power) == {(n, t) for n in (6, 10, 20)
                          for t in ("mixed", "ttest", "wilcoxon", "mcnemar")}
    # the mixed model detects the paper's difference (66.9 vs 90 %) at least as often as
    # the paired t-test, its check (within Monte-Carlo error)
    for n in (6, 10, 20):
        mixed, t = power[n, "mixed"], power[n, "ttest"]
        se = math.hypot(float(mixed["mc_se"]), float(t["mc_se"]))
        assert float(mixed["rejected"]) >= float(t["rejected"]) - 3 * se
    readme = {(int(r["n_participants"]), r["test"]): r
              for r in read_rows(RESULTS / "readme-power.tsv")
              if r["run"] == "variance" and r["comparison"] == "accuracy"}
    for (n, test), r in power.items():
        if (n, test) not in readme:
            continue  # the mixed model: tart power runs it only with --tests mixed
        other = readme[n, test]
        se = math.hypot(float(r["mc_se"]), float(other["mc_se"]))
        assert abs(float(r["rejected"]) - float(other["power"])) <= 4 * se + 1e-9, (n, test)
