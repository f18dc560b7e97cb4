"""The tables of docs/exploration.md are what ``benchmarks/bench_exploration.py table`` renders
from the committed results files (parameter recovery, the model recovery, and the human policy
beside the strategies), every cell."""

from __future__ import annotations

from pathlib import Path

import pytest

from benchmarks import bench_exploration

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def rendered(monkeypatch):
    monkeypatch.chdir(ROOT)
    return bench_exploration.tables()


def test_every_table_of_the_page_is_rendered_from_the_results(rendered):
    page = bench_exploration.page_tables((ROOT / "docs" / "exploration.md").read_text("utf-8"))
    assert set(page) == set(rendered)
    for name, table in rendered.items():
        assert page[name] == table.strip(), name


def test_the_recovery_covers_every_parameter_in_at_least_90_percent(monkeypatch):
    """The issue's bar, on the committed 240 simulated participants per scenario."""
    monkeypatch.chdir(ROOT)
    import pandas as pd

    from study.exploration.recovery import recovery_table

    frame = pd.read_csv(bench_exploration.RECOVERY, sep="\t", na_values=["n/a"],
                        keep_default_na=False)
    for scenario, cell in frame.groupby("scenario"):
        table = recovery_table(cell.assign(covered=cell["covered"].astype(bool)))
        assert (table["participants"] >= 200).all(), scenario
        assert (table["coverage"] >= 0.9).all(), (scenario, table.to_dict("records"))


def test_in_the_demo_the_human_policy_explores_closer_to_its_participant(monkeypatch):
    """The issue's bar, on the committed demo results: the human-policy robot's JS to its own
    participant below every exploring strategy's (YOTO explores not at all, and the paper
    leaves it out of the JS comparison), paired over participants, Wilcoxon p < 0.05."""
    monkeypatch.chdir(ROOT)
    from scipy.stats import wilcoxon

    frame = bench_exploration.read_play()
    summary = bench_exploration.per_participant(frame[frame["family"] == "demo"])
    own = summary.pivot(index="participant", columns="group", values="js_own")
    assert len(own) >= 10
    for strategy in ("variance", "entropy", "random"):
        difference = own["human"] - own[strategy]
        assert difference.mean() < 0, strategy
        assert wilcoxon(difference, method="exact").pvalue < 0.05, strategy
