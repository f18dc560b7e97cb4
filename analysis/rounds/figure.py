"""The entropy-over-rounds figure (the paper's Fig. 4, right panel): mean and 95 % band."""

from __future__ import annotations

from collections.abc import Mapping

import pandas as pd
from matplotlib.figure import Figure

__all__ = ["entropy_figure"]


def entropy_figure(summary: pd.DataFrame, title: str = "",
                   colours: Mapping[str, str] | None = None) -> Figure:
    """Mean entropy of the prediction against round, one line and 95 % band per strategy.

    Parameters
    ----------
    summary : pandas.DataFrame
        One configuration's rows of :func:`analysis.rounds.entropy.entropy_by_round`.
    title : str
        Figure title (e.g. the configuration).
    colours : mapping of str to str, optional
        Colour per strategy (the report's, so a strategy keeps its colour).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib

    from analysis.figures import RC
    from analysis.groups import group_colours, group_title

    with matplotlib.rc_context(RC):
        fig = Figure(figsize=(4.4, 3.0), layout="constrained")
        ax = fig.subplots()
        groups = list(dict.fromkeys(summary["group"].astype(str)))
        own = group_colours(groups)
        for group in groups:
            part = summary[summary["group"].astype(str) == group]
            x = part["round"].to_numpy(float)
            c = (colours or own).get(group, own[group])
            ax.fill_between(x, part["ci_low"].to_numpy(float), part["ci_high"].to_numpy(float),
                            color=c, alpha=0.18, linewidth=0)
            ax.plot(x, part["mean"].to_numpy(float), color=c, label=group_title(group),
                    linewidth=1.4, marker="o" if len(x) == 1 else None, markersize=3)
        ax.set_xlabel("Round")
        ax.set_ylabel("Entropy of the prediction (nats)")
        ax.set_ylim(bottom=0)
        ax.legend(frameon=False, fontsize=7, title="95 % CI shaded", title_fontsize=7)
        if title:
            ax.set_title(title, fontsize=9)
    return fig
