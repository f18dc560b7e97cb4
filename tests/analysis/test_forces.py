"""Press forces per run: the distribution by hand, and the table ``tart analyze`` writes."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis.touches import force_distribution
from protocols import TOUCHES, read_table, records_from_frame, write_table
from tart.cli import main


def test_distribution_by_hand():
    touches = pd.DataFrame({
        "session": ["b"] * 5 + ["a"] * 2 + ["p01"] * 2,
        "force_n": [2.0, 4.0, 6.0, 8.0, 10.0, 1.0, 3.0, None, None],
        "peak_force_n": [2.0, 5.0, 6.0, 9.0, 12.0, 2.0, 3.0, None, None],
        "force_threshold_n": [2.0, 4.0, 5.0, 6.0, 8.0, None, None, None, None],
        "depth_mm": [0.1, 0.2, 0.3, 0.4, 0.5, -0.5, 0.5, None, None]})
    table = force_distribution(touches).set_index("run")
    assert list(table.index) == ["a", "b"]  # the human p01 (no forces) is left out
    b, a = table.loc["b"], table.loc["a"]
    assert b["n"] == 5 and a["n"] == 2
    # forces 2, 4, 6, 8, 10: median 6; p95 at rank 0.95 * 4 = 3.8 -> 8 + 0.8 * 2 = 9.6
    assert (b["force_median"], b["force_p95"], b["force_max"]) == pytest.approx((6.0, 9.6, 10.0))
    # peaks 2, 5, 6, 9, 12: p95 = 9 + 0.8 * 3 = 11.4
    assert (b["peak_median"], b["peak_p95"], b["peak_max"]) == pytest.approx((6.0, 11.4, 12.0))
    # ratios 1, 1.25, 1.2, 1.5, 1.5: sorted 1, 1.2, 1.25, 1.5, 1.5
    assert (b["ratio_median"], b["ratio_max"], b["ratio_n"]) == pytest.approx((1.25, 1.5, 5))
    assert b["depth_median"] == pytest.approx(0.3)
    # run a recorded no thresholds: no ratio, but its forces and depths
    assert np.isnan(a["ratio_median"]) and a["ratio_n"] == 0
    assert (a["force_median"], a["depth_median"], a["depth_max"]) == pytest.approx((2.0, 0.0, 0.5))
    # nothing pressed (humans, synthetic, old files): an empty table with the columns
    empty = force_distribution(touches[touches["session"] == "p01"])
    assert empty.empty and "peak_max" in empty.columns


def test_analyze_writes_the_press_force_table(small_records, tmp_path):
    data = tmp_path / "data"
    shutil.copytree(small_records, data)
    path = sorted(Path(data).rglob("*_events.tsv"))
    robot = next(p for p in path if "derivatives" in p.parts)
    rows = records_from_frame(read_table(robot), TOUCHES)
    run = rows[0].session
    pressed = [dataclasses.replace(r, force_n=3.0 + k, peak_force_n=4.0 + k,
                                   force_threshold_n=3.0 + k, depth_mm=0.5)
               if r.session == run and k < 3 else r for k, r in enumerate(rows)]
    write_table(robot, pressed, TOUCHES)
    out = tmp_path / "report"
    assert main(["analyze", str(data), "--out", str(out), "--no-figures"]) == 0
    table = pd.read_csv(out / "tables" / "press_forces.csv")
    assert list(table["run"]) == [run] and table["n"].iloc[0] == 3
    # peaks 4, 5, 6 over thresholds 3, 4, 5: ratios 1.333, 1.25, 1.2
    assert table["peak_max"].iloc[0] == pytest.approx(6.0)
    assert table["ratio_max"].iloc[0] == pytest.approx(4.0 / 3.0)
    assert table["ratio_median"].iloc[0] == pytest.approx(1.25)
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "Press forces" in html and 'href="tables/press_forces.csv"' in html
    # the unmodified records have no forces: no such table
    plain = tmp_path / "plain"
    assert main(["analyze", small_records, "--out", str(plain), "--no-figures"]) == 0
    assert not (plain / "tables" / "press_forces.csv").exists()
