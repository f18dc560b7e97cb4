"""The prediction's entropy over rounds per strategy (the paper's Fig. 4), checked by hand.

Two strategies, three trials each, rounds 0–2 (entropies in nats):

=========  ==================  ==================
trial      Variance (agent v)  Entropy (agent e)
=========  ==================  ==================
1          1.2, 0.6, 0.3       1.2, 0.9, 0.7
2          1.0, 0.4, 0.2       1.0, 0.8, 0.6
3          1.1, 0.5, 0.1       1.1, 0.7, 0.5
=========  ==================  ==================

plus a YOTO trial (agent y) with round 0 only (entropy 1.3).
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd
import pytest

from analysis.report import build_report
from analysis.rounds.entropy import entropy_area, entropy_by_round, entropy_differences
from analysis.synthetic import write_synthetic_records

V = [[1.2, 0.6, 0.3], [1.0, 0.4, 0.2], [1.1, 0.5, 0.1]]
E = [[1.2, 0.9, 0.7], [1.0, 0.8, 0.6], [1.1, 0.7, 0.5]]
T_975_DF2 = 4.302653  # two-sided 95 % t quantile, 2 degrees of freedom (printed tables)


@pytest.fixture()
def frames() -> tuple[pd.DataFrame, pd.DataFrame]:
    trials = pd.DataFrame({
        "agent": ["v"] * 3 + ["e"] * 3 + ["y"], "trial": [1, 2, 3, 1, 2, 3, 1],
        "group": ["variance"] * 3 + ["entropy"] * 3 + ["yoto"], "configuration": ["c"] * 7})
    rows = [(agent, t + 1, r, value) for agent, table in (("v", V), ("e", E))
            for t, values in enumerate(table) for r, value in enumerate(values)]
    rows.append(("y", 1, 0, 1.3))
    rounds = pd.DataFrame(rows, columns=["agent", "trial", "round", "entropy"])
    return rounds, trials


def test_mean_and_t_interval_per_round(frames):
    rounds, trials = frames
    out = entropy_by_round(rounds, trials, order=["variance", "entropy", "yoto"])
    assert out["group"].tolist() == ["variance"] * 3 + ["entropy"] * 3 + ["yoto"]
    v1 = out[(out["group"] == "variance") & (out["round"] == 1)].iloc[0]
    # round 1 of Variance: 0.6, 0.4, 0.5 -> mean 0.5, SD sqrt((0.01 + 0.01 + 0) / 2) = 0.1,
    # half width 4.302653 * 0.1 / sqrt(3) = 0.248414
    assert v1["n_trials"] == 3
    assert v1["mean"] == pytest.approx(0.5)
    assert v1["sd"] == pytest.approx(0.1)
    assert v1["ci_low"] == pytest.approx(0.5 - T_975_DF2 * 0.1 / math.sqrt(3), abs=1e-6)
    assert v1["ci_high"] == pytest.approx(0.748414, abs=1e-6)
    e0 = out[(out["group"] == "entropy") & (out["round"] == 0)].iloc[0]
    assert e0["mean"] == pytest.approx(1.1)  # (1.2 + 1.0 + 1.1) / 3
    yoto = out[out["group"] == "yoto"].iloc[0]  # one trial: a mean, no interval
    assert (yoto["round"], yoto["n_trials"], yoto["mean"]) == (0, 1, pytest.approx(1.3))
    assert math.isnan(yoto["ci_low"]) and math.isnan(yoto["sd"])


def test_area_is_the_mean_over_rounds_after_the_first(frames):
    rounds, trials = frames
    out = entropy_area(rounds, trials, order=["variance", "entropy", "yoto"])
    assert out["group"].tolist() == ["variance", "entropy"]  # YOTO has no round >= 1
    v, e = out.iloc[0], out.iloc[1]
    # Variance: (0.6 + 0.3) / 2 = 0.45, (0.4 + 0.2) / 2 = 0.30, (0.5 + 0.1) / 2 = 0.30
    # -> mean 0.35, SD sqrt((0.1^2 + 0.05^2 + 0.05^2) / 2) = sqrt(0.0075) = 0.0866025
    assert v["mean"] == pytest.approx(0.35)
    assert v["sd"] == pytest.approx(0.0866025, abs=1e-6)
    assert v["start"] == pytest.approx(1.1)
    # Entropy: 0.8, 0.7, 0.6 -> mean 0.7, SD 0.1
    assert e["mean"] == pytest.approx(0.7)
    assert e["ci_high"] == pytest.approx(0.7 + T_975_DF2 * 0.1 / math.sqrt(3), abs=1e-6)


def test_welch_difference_between_strategies(frames):
    rounds, trials = frames
    out = entropy_differences(rounds, trials, order=["variance", "entropy", "yoto"])
    assert len(out) == 1
    row = out.iloc[0]
    assert (row["group_a"], row["group_b"], row["n_a"], row["n_b"]) == ("variance", "entropy", 3, 3)
    # diff 0.35 - 0.7 = -0.35; squared SEs 0.0075 / 3 = 0.0025 and 0.01 / 3 = 0.0033333,
    # SE = sqrt(0.0058333) = 0.0763763; Welch df = 0.0058333^2 / (0.0025^2 / 2 + 0.0033333^2 / 2)
    # = 3.92; t quantile(0.975, 3.92) = 2.799 (between the tables' 2.776 at 4 df and 3.182
    # at 3, close to 4) -> half width 2.799 * 0.0763763 = 0.2138
    assert row["diff"] == pytest.approx(-0.35)
    half = (row["ci_high"] - row["ci_low"]) / 2
    assert half == pytest.approx(2.799 * 0.0763763, rel=1e-3)
    assert row["p_val"] < 0.05  # t = 0.35 / 0.0764 = 4.58 on 3.92 df: p ~ 0.011
    assert row["p_val"] == pytest.approx(0.011, abs=0.002)


def test_rounds_of_trials_not_given_are_left_out(frames):
    rounds, trials = frames
    out = entropy_by_round(rounds, trials[trials["agent"] != "e"])
    assert set(out["group"]) == {"variance", "yoto"}


def test_the_report_has_the_section(tmp_path: Path):
    root = tmp_path / "data"
    write_synthetic_records(root, participants=2, rounds=3, seeds=1, n_fabrics=4, seed=1)
    report = build_report(root)
    section = next(s for s in report.sections if s.title.startswith("Entropy over rounds"))
    names = [i.name for i in section.items]
    assert names[:3] == ["entropy_rounds", "entropy_area", "entropy_differences"]
    assert any(n.startswith("entropy_rounds_") for n in names[3:])
    table = section.items[0].data
    # every (configuration, strategy, round) once, rounds 0..3
    assert not table.duplicated(["configuration", "group", "round"]).any()
    assert sorted(table["round"].unique()) == [0, 1, 2, 3]
    fig = next(i for i in section.items if i.name.startswith("entropy_rounds_")).draw()
    assert fig.axes[0].get_ylabel().startswith("Entropy")
