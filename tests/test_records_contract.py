"""The records contract: what must be equal on every CPU, and the bound on what may differ.

The bound (``ROUNDS_ATOL``) must lie above every difference the CPU's kernel paths make
and below what any real change of the learner makes. Both sides were measured by
``benchmarks/bench_kernel_paths.py`` (``benchmarks/results/kernel-paths.tsv``); these
tests keep the bound between them, and check the comparison itself on tables made by
hand.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from benchmarks._tsv import read_rows
from tests.records_contract import ROUNDS_ATOL, float_differences

RESULTS = Path(__file__).resolve().parents[1] / "benchmarks" / "results" / "kernel-paths.tsv"

MARGIN = 10
"""The bound is at least this many times the largest kernel-path difference measured."""

REAL_CHANGE_FACTOR = 100
"""Every real change of the learner moves some cell by at least this many bounds."""

OTHER_MACHINE = abs(0.3005542630731364 - 0.30055476559345035)
"""The one rounds-cell difference quoted from an AVX2 EPYC that had no AVX-512 (issue 33:
5.0e-7 absolute, 1.7e-6 relative; its 23 other differing cells were not quoted), with
every choice the same."""

STORED = "agent\tround\tp_1\tvar_1\ttouched\nv1\t0\t0.30055476559345035\t1.8e-09\tn/a\n"


def test_last_digits_of_another_instruction_set_pass():
    # the two values of issue 33's failing line: 5.0e-7 apart
    got = STORED.replace("0.30055476559345035", "0.3005542630731364")
    assert float_differences(got, STORED).faults == []
    # a variance of 1.8e-9 against 2.1e-9: no change at this bound (a relative one would fail)
    assert float_differences(STORED.replace("1.8e-09", "2.1e-09"), STORED).faults == []


def test_a_change_of_a_float_beyond_the_bound_is_named():
    # 0.30055476559345035 + 3e-5 = 0.30058476559345035: 1.5 bounds away
    got = STORED.replace("0.30055476559345035", "0.30058476559345035")
    report = float_differences(got, STORED)
    assert report.faults == ["line 2 p_1: 0.30058476559345035 != 0.30055476559345035"]
    assert report.max_abs == pytest.approx(3e-5, rel=1e-9)


def test_every_cell_that_is_not_a_learner_float_is_exact():
    assert float_differences(STORED.replace("n/a", "3"), STORED).faults == [
        "line 2 touched: 3 != n/a"]
    assert float_differences(STORED.replace("v1\t0", "v1\t1"), STORED).faults == [
        "line 2 round: 1 != 0"]
    extra = float_differences(STORED + "v1\t1\t0.5\t0.1\t2\n", STORED)
    assert not extra.structure_equal and extra.faults[0].startswith("3 lines")


def test_a_float_that_became_a_missing_value_is_a_fault():
    assert float_differences(STORED.replace("1.8e-09", "n/a"), STORED).faults == [
        "line 2 var_1: n/a != 1.8e-09"]


def _rows(kind: str) -> list[dict[str, str]]:
    rows = [row for row in read_rows(RESULTS) if row["kind"] == kind]
    assert rows, f"{RESULTS}: no {kind!r} rows (rerun benchmarks/bench_kernel_paths.py)"
    return rows


def test_the_bound_is_above_every_kernel_path_with_a_margin():
    paths = _rows("kernel path")
    # the measured paths cover torch, oneDNN, MKL, numpy and XLA, and the native one
    assert {"native", "torch-default", "mkl-compatible", "numpy-baseline", "baseline"} <= {
        row["case"] for row in paths}
    covered = [row for row in paths if "renders equal" in row["took_effect"]]
    assert len(covered) >= 8
    for row in covered:  # the contract covers the learner on the same images
        assert row["choices_equal"] == "True", row["case"]
        assert float(row["max_abs_difference"]) * MARGIN <= ROUNDS_ATOL, row["case"]
    assert OTHER_MACHINE * MARGIN <= ROUNDS_ATOL
    # where the renders moved (oneDNN's SSE4.1 path), the replay records (no renders) still hold
    for row in paths:
        assert float(row["max_abs_replay"]) * MARGIN <= ROUNDS_ATOL, row["case"]


def test_some_kernel_path_moves_the_learner_so_the_bound_is_exercised():
    moved = [row for row in _rows("kernel path")
             if "renders equal" in row["took_effect"] and float(row["max_abs_difference"]) > 0]
    assert {row["case"] for row in moved} >= {"torch-default", "mkl-compatible", "ci-second-path"}


def test_every_real_change_of_the_learner_fails_the_contract_by_far():
    changes = _rows("learner change")
    assert len(changes) >= 4
    for row in changes:
        assert float(row["max_abs_difference"]) >= REAL_CHANGE_FACTOR * ROUNDS_ATOL, row["case"]


def test_the_docs_table_is_the_benchmarks_rendering():
    from benchmarks.bench_kernel_paths import DOC, END, START, render_table

    text = DOC.read_text(encoding="utf-8")
    block = text.split(START, 1)[1].split(END, 1)[0]
    assert block == "\n" + render_table(read_rows(RESULTS))


def test_the_docs_prose_quotes_the_results():
    from benchmarks.bench_kernel_paths import DOC

    text = " ".join(DOC.read_text(encoding="utf-8").split())
    rows = {row["case"]: row for row in read_rows(RESULTS)}
    assert ROUNDS_ATOL == 2e-5 and "**Within 2e-5, absolute, on every CPU**" in text
    assert f"at least {MARGIN} times every difference" in text
    assert "at most a hundredth" in text and REAL_CHANGE_FACTOR == 100
    assert round(ROUNDS_ATOL / OTHER_MACHINE, -1) == 40 and "40 times the one quoted" in text
    # "the learner's floats moved up to 1e-4 to 5e-2" where the renders changed
    moved = [float(row["max_abs_difference"]) for row in rows.values()
             if row["kind"] == "kernel path" and "renders differ" in row["took_effect"]]
    assert moved and all(1e-4 <= m < 6e-2 for m in moved), moved
    assert "up to 1e-4 to 5e-2" in text
