"""The leave-one-family-out tables of docs/robot-pretraining.md are what
``benchmarks/lofo_table.py`` renders from the results files (every cell after the labels)."""

from __future__ import annotations

from pathlib import Path

import pytest

from benchmarks.lofo_table import cells, paired_tests, read_trials, wide_table

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "robot-pretraining.md"
RESULTS = ROOT / "benchmarks" / "results"


def doc_table(header_start: str) -> list[list[str]]:
    """The rows (cells after the two label columns) of the doc's table whose header begins so."""
    lines = DOC.read_text(encoding="utf-8").splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(header_start))
    rows = []
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip("|").split("|")])
    return rows


def body(rows: list[list[str]], skip: int) -> list[list[str]]:
    return [r[skip:] for r in rows]


@pytest.mark.parametrize(("results", "representations", "header"), [
    ("lofo-active-trials.tsv", ["random", "tactile"],
     "| held-out family | trunk | yoto @5 |"),
    ("lofo-active-reference-trials.tsv", ["tactile"],
     "| held-out family | trunk | variance @9 |"),
])
def test_each_lofo_table_is_rendered_from_its_trials(results, representations, header):
    trials = read_trials([RESULTS / results])
    summary = cells(trials[trials["representation"].isin(representations)])
    rendered = [[c.strip() for c in line.strip("|").split("|")]
                for line in wide_table(summary, representations).splitlines()]
    documented = doc_table(header)
    assert [r[0] for r in documented] == [r[0] for r in rendered]  # families, in order
    assert body(documented, 2) == body(rendered, 2)


def test_the_paired_table_is_rendered_from_the_reference_trials():
    trials = read_trials([RESULTS / "lofo-active-reference-trials.tsv"])
    summary = cells(trials)
    tests = paired_tests(trials, summary, "random")
    documented = doc_table("| representation | budget | strategy | layouts |")[2:]
    assert len(documented) == len(tests)
    for row, t in zip(documented, tests.itertuples(), strict=True):
        assert row[2].rstrip(" *") == t.strategy and row[2].endswith("*") == t.best
        assert row[3:] == [str(t.layouts), f"{t.accuracy:.3f}", f"{t.accuracy_against:.3f}",
                           f"{t.difference:+.3f} ({t.se:.3f})", f"{t.df:.1f}",
                           f"{t.p_fabrics:.3g}", f"{t.p_fabrics_holm:.3g}",
                           f"{t.wins} / {t.losses}", f"{t.p_mcnemar:.3g}"]
