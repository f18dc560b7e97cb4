"""Figures stay readable at any number of groups: no axis text overlaps another."""

from __future__ import annotations

import shutil

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from analysis.figures import (
    accuracy_figure,
    heatmap_figure,
    most_touched_figure,
    text_overlaps,
)
from analysis.report import Plot, build_report
from study.design_files import write_study_design
from tart.cli import main

GROUPS = ["humans", "simulated"] + [f"{s}@{b}" for s in ("variance", "entropy", "random",
                                                          "toptwo") for b in (7, 9, 15)]


def test_the_checker_sees_an_overlap():
    fig = Figure(figsize=(2.0, 1.5))
    ax = fig.subplots()
    ax.set_xticks(range(4), ["Variance (9 touches)"] * 4)
    assert text_overlaps(fig)


@pytest.mark.parametrize("n", [2, 5, 9, len(GROUPS)])
def test_bar_figures_with_many_groups(n):
    groups = GROUPS[:n]
    acc = pd.DataFrame({"group": groups, "mean": np.linspace(0.5, 0.9, n),
                        "pooled": np.linspace(0.5, 0.9, n), "t_low": np.linspace(0.4, 0.8, n),
                        "t_high": np.linspace(0.6, 0.95, n)})
    assert text_overlaps(accuracy_figure(acc)) == []
    table = pd.DataFrame({"group": groups, "share": np.linspace(0.2, 0.7, n)})
    assert text_overlaps(most_touched_figure(table)) == []
    matrix = pd.DataFrame(np.random.default_rng(0).random((10, n)),
                          index=[f"sim{i:02d}" for i in range(1, 11)], columns=groups)
    assert text_overlaps(heatmap_figure(matrix, "JS distance")) == []


def test_every_figure_of_a_report_with_humans_and_simulated(small_records, tmp_path):
    data = tmp_path / "data"
    shutil.copytree(small_records, data)
    design = tmp_path / "design"
    write_study_design(["F01", "F02", "F03", "F04", "F05"], 2, 3, design)
    assert main(["simulate", "participants", "--design", str(design), "--n", "2",
                 "--seed", "1", "--out", str(data)]) == 0
    report = build_report(data)
    plots = [i for s in report.sections for i in s.items if isinstance(i, Plot)]
    assert len(plots) >= 10
    for plot in plots:
        assert text_overlaps(plot.draw()) == [], plot.name
