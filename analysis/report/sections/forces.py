"""Press forces of the robot on hardware, per run (shown only when touches recorded a force)."""

from __future__ import annotations

from collections.abc import Iterator

import pandas as pd

from analysis.report.items import Context, Table, section
from analysis.report.tables import fmt_number
from analysis.touches import force_distribution

_MEASURES = {"force": "Force at capture (N)", "peak": "Peak force (N)", "depth": "Depth (mm)",
             "ratio": "Peak / threshold"}


def force_display(table: pd.DataFrame) -> pd.DataFrame:
    """The cells of :func:`analysis.touches.force_distribution` as the report shows them.

    Parameters
    ----------
    table : pandas.DataFrame
        The output of :func:`analysis.touches.force_distribution`.

    Returns
    -------
    pandas.DataFrame
        Run, touches, then median / p95 / max of each measure, formatted (units in the
        headers).

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"session": ["r1"], "force_n": [3.0], "peak_force_n": [3.3],
    ...                   "force_threshold_n": [3.0], "depth_mm": [0.5]})
    >>> [str(v) for v in force_display(force_distribution(t)).iloc[0]][:4]
    ['r1', '1', '3.00', '3.00']
    """
    out = pd.DataFrame({"Run": table["run"], "Touches": table["n"]})
    for short, title in _MEASURES.items():
        for stat in ("median", "p95", "max"):
            out[f"{title} {stat}"] = [fmt_number(v, 2) for v in table[f"{short}_{stat}"]]
    return out


@section(60, "Press forces")
def forces_section(ctx: Context) -> Iterator[Table]:
    """Force at capture, peak force, depth and overshoot per robot run on hardware."""
    forces = force_distribution(ctx.records.touches)
    if not len(forces):
        return
    yield Table(
        "press_forces", "Press force and depth per robot run (hardware arm)",
        "Robot touches with a recorded force: force at capture, peak force during the press, "
        "depth below the calibrated contact and peak / threshold; median, 95th percentile "
        "(linear) and max per run.", forces, force_display(forces))
