"""Figures: matplotlib (object API, Agg), saved as PNG and PDF with the same bytes every time.

Each function takes the tidy frame an analysis function returned and gives back
a :class:`matplotlib.figure.Figure`; :func:`save_figure` writes it. No pyplot
state is used, so figures never leak between calls.
"""

from __future__ import annotations

import itertools
import textwrap
from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from analysis.groups import PALETTE, group_colours, group_title
from analysis.learning import CURVE_MEASURES
from protocols.records import INITIAL_TOUCHES

__all__ = [
    "RC",
    "accuracy_figure",
    "confusion_figure",
    "heatmap_figure",
    "learning_figure",
    "most_touched_figure",
    "power_figure",
    "save_figure",
    "text_overlaps",
    "touches_distribution_figure",
    "touches_per_trial_figure",
]

# Fixed fonts and hash salt: the same figure gives the same bytes on every run.
RC = {
    "font.family": "DejaVu Sans",
    "font.size": 9,
    "svg.hashsalt": "tart",
    "pdf.fonttype": 42,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "figure.dpi": 100,
}
_EXTRA = list(PALETTE[4:])  # lines that are not groups (the power figure's tests)


def _colours(groups: Sequence[object], colours: Mapping[str, str] | None) -> list[str]:
    """The colour of each of ``groups``: from ``colours`` (the report's, so a group keeps
    its colour in every figure), else by place among ``groups``."""
    own = group_colours(groups)
    return [(colours or own).get(str(g), own[str(g)]) for g in groups]


def save_figure(fig: Figure, stem: str | Path) -> list[Path]:
    """Write ``stem.png`` (150 dpi) and ``stem.pdf`` without timestamps; return the paths.

    The constrained layout is computed once (unless the figure was laid out to fit its
    labels and has not changed since), and both files are drawn with it: matplotlib
    would otherwise lay the figure out again, with an extra pass over every artist,
    for each file it saves.
    """
    stem = Path(stem)
    png, pdf = stem.with_suffix(".png"), stem.with_suffix(".pdf")
    engine = fig.get_layout_engine()
    with matplotlib.rc_context(RC):
        try:
            if engine is not None and fig.stale:
                _agg_canvas(fig)
                engine.execute(fig)
            fig.set_layout_engine(None)
            fig.savefig(png, dpi=150, metadata={"Software": None})
            fig.savefig(pdf, metadata={"CreationDate": None, "ModDate": None, "Producer": None,
                                       "Creator": None})
        finally:
            fig.set_layout_engine(engine)
    return [png, pdf]


def _figure(width: float, height: float, **kwargs) -> tuple[Figure, object]:
    with matplotlib.rc_context(RC):
        fig = Figure(figsize=(width, height), layout="constrained")
        axes = fig.subplots(**kwargs)
    return fig, axes


def _agg_canvas(fig: Figure):
    """The figure's canvas, made an Agg one so it can be drawn and measured."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    if not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    return fig.canvas


_Pending = tuple  # (axes, tick positions, labels) whose fit is still to be checked


def _category_labels(ax, positions, labels, width: int = 12, fit: bool = True) -> _Pending:
    """Tick labels for categories that never overlap, however many there are.

    Long names are wrapped at ``width`` characters; if neighbouring labels
    still overlap once laid out, they are written vertically (one line each), so
    ticks one text height apart or more never collide. With ``fit=False`` the
    check is left to the caller (:func:`_fit_labels`), so that a figure of several
    axes is laid out once for all of them, when it is complete.
    """
    wrapped = [textwrap.fill(str(label), width, break_long_words=False) for label in labels]
    ax.set_xticks(positions, wrapped)
    pending = (ax, list(positions), [str(label) for label in labels])
    if fit:
        _fit_labels(ax.figure, [pending])
    return pending


def _fit_labels(fig: Figure, pending: Sequence[_Pending]) -> None:
    """Lay ``fig`` out once (nothing drawn) and turn overlapping category labels."""
    if not pending:
        return
    _agg_canvas(fig)
    engine = fig.get_layout_engine()
    if engine is not None:
        engine.execute(fig)  # what drawing would do first: measures only what the layout needs
    else:
        fig.draw_without_rendering()
    turned = False
    for ax, positions, labels in pending:
        ticks = [t for t in ax.get_xticklabels() if t.get_visible() and t.get_text()]
        boxes = [t.get_window_extent() for t in ticks]
        if any(a.x1 + 2 > b.x0 for a, b in itertools.pairwise(boxes)):
            turned = True
            ax.set_xticks(positions, labels)
            for tick in ax.get_xticklabels():
                tick.set_rotation(90)
                tick.set_horizontalalignment("center")
    if not turned:
        fig.stale = False  # measuring marked it stale; the layout just drawn still holds


def text_overlaps(fig: Figure) -> list[tuple[str, str]]:
    """Pairs of axis texts (tick labels, axis labels, titles) of a figure that overlap.

    For checking layouts: draws the figure and compares the rendered boxes of
    the texts of each axes (x tick labels among themselves and against the x
    label, y tick labels likewise, and the title against the tick labels).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure to check.

    Returns
    -------
    list of (str, str)
        The texts of each overlapping pair (empty when none overlap).

    Examples
    --------
    >>> fig = Figure(figsize=(1.0, 1.0)); ax = fig.subplots()
    >>> _ = ax.set_xticks([0, 1], ["a very long label", "another long label"])
    >>> len(text_overlaps(fig)) > 0
    True
    """
    canvas = _agg_canvas(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    out = []

    def visible(texts):
        return [t for t in texts if t.get_visible() and t.get_text().strip()]

    for ax in fig.axes:
        if not ax.get_visible():
            continue
        groups = [visible(ax.get_xticklabels()) + visible([ax.xaxis.label]),
                  visible(ax.get_yticklabels()) + visible([ax.yaxis.label]),
                  visible([ax.title]) + visible(ax.get_xticklabels())]
        for texts in groups:
            boxes = [(t.get_text(), t.get_window_extent(renderer)) for t in texts]
            for (ta, a), (tb, b) in itertools.combinations(boxes, 2):
                if a.overlaps(b) and min(a.x1, b.x1) - max(a.x0, b.x0) > 0.5 and \
                        min(a.y1, b.y1) - max(a.y0, b.y0) > 0.5:
                    out.append((ta, tb))
    return out


def accuracy_figure(acc: pd.DataFrame, chance: float = 0.25,
                    colours: Mapping[str, str] | None = None) -> Figure:
    """Bars of each group's mean accuracy with its t interval over agents, chance dashed.

    ``colours`` (group → colour, :func:`analysis.groups.group_colours`) defaults to
    the groups' places in ``acc``; the other figures of groups take it alike.
    """
    with matplotlib.rc_context(RC):
        fig, ax = _figure(max(3.2, 0.9 * len(acc) + 1.2), 2.8)
        x = np.arange(len(acc))
        mean = acc["mean"].to_numpy(float)
        low = np.nan_to_num(np.clip(mean - acc["t_low"].to_numpy(float), 0, None))
        high = np.nan_to_num(np.clip(acc["t_high"].to_numpy(float) - mean, 0, None))
        ax.bar(x, mean, color=_colours(list(acc["group"]), colours), width=0.65)
        ax.errorbar(x, mean, yerr=[low, high], fmt="none", ecolor="black", capsize=3,
                    linewidth=1)
        ax.axhline(chance, color="black", linestyle="--", linewidth=0.8)
        ax.text(len(acc) - 0.5, chance + 0.01, "chance", ha="right", va="bottom", fontsize=7)
        for xi, m in zip(x, mean, strict=True):
            ax.text(xi, 0.02, f"{100 * m:.1f}%", ha="center", va="bottom", fontsize=7,
                    color="white")
        ax.set_ylim(0, 1)
        ax.set_ylabel("Accuracy")
        _category_labels(ax, x, [group_title(g) for g in acc["group"]])
    return fig


def touches_per_trial_figure(tpt: pd.DataFrame, initial: int = INITIAL_TOUCHES) -> Figure:
    """Mean touches per design trial across participants, standard-error bars.

    A dotted line marks ``initial`` touches (one visit to every object).
    """
    with matplotlib.rc_context(RC):
        fig, ax = _figure(max(4.0, 0.18 * len(tpt) + 1.5), 2.6)
        x = tpt["design_trial"].to_numpy(int)
        ax.bar(x, tpt["mean"].to_numpy(float), yerr=tpt["se"].fillna(0).to_numpy(float),
               color=group_colours(["humans"])["humans"], alpha=0.8, capsize=2, width=0.75,
               error_kw={"linewidth": 0.8})
        ax.axhline(initial, color="black", linestyle=":", linewidth=0.8)
        ax.set_xticks(x, [str(v) for v in x], fontsize=6)
        ax.set_xlim(x.min() - 0.7, x.max() + 0.7)
        ax.set_xlabel("Design trial")
        ax.set_ylabel("Touches (mean ± SE)")
    return fig


def touches_distribution_figure(dist: pd.DataFrame,
                                colours: Mapping[str, str] | None = None) -> Figure:
    """Share of each group's trials that used each number of touches."""
    counts = [c for c in dist.columns if isinstance(c, int)]
    shades = _colours(list(dist.iloc[:, 0]), colours)
    shares = dist[counts].to_numpy(float)
    with matplotlib.rc_context(RC):
        fig, ax = _figure(max(4.0, 0.45 * len(counts) * max(1, len(dist)) / 2 + 1.5), 2.6)
        width = 0.8 / max(1, len(dist))
        x = np.arange(len(counts))
        for i, values in enumerate(shares):
            share = values / values.sum() if values.sum() else values
            ax.bar(x + (i - (len(dist) - 1) / 2) * width, share, width=width,
                   color=shades[i], label=group_title(dist.iloc[i, 0]))
        ax.set_xticks(x, [str(c) for c in counts])
        ax.set_xlabel("Touches in the trial")
        ax.set_ylabel("Share of trials")
        ax.legend(frameon=False, fontsize=7, ncols=min(5, len(dist)))
    return fig


def heatmap_figure(matrix: pd.DataFrame, label: str, vmin: float = 0.0,
                   vmax: float | None = None, fmt: str = "{:.2f}", cmap: str = "YlOrRd",
                   xlabel: str = "", ylabel: str = "", ax=None) -> Figure:
    """An annotated heatmap of a matrix (NaN cells left blank)."""
    with matplotlib.rc_context(RC):
        if ax is None:
            n_rows, n_cols = matrix.shape
            fig, ax = _figure(max(3.0, 0.5 * n_cols + 1.8), max(2.4, 0.38 * n_rows + 1.2))
        fig = ax.figure
        _fit_labels(fig, [_heatmap(ax, matrix, label, vmin, vmax, fmt, cmap, xlabel, ylabel)])
    return fig


def _heatmap(ax, matrix: pd.DataFrame, label: str, vmin: float, vmax: float | None, fmt: str,
             cmap: str, xlabel: str, ylabel: str) -> _Pending:
    """Draw the heatmap on ``ax``; return its category labels, still to be fitted."""
    fig = ax.figure
    values = matrix.to_numpy(dtype=float)
    top = vmax if vmax is not None else (np.nanmax(values) if np.isfinite(values).any()
                                         else 1.0)
    image = ax.imshow(np.ma.masked_invalid(values), cmap=cmap, vmin=vmin, vmax=top,
                      aspect="auto")
    norm = image.norm
    for (r, c), v in np.ndenumerate(values):
        if np.isfinite(v):
            shade = image.cmap(norm(v))
            light = 0.299 * shade[0] + 0.587 * shade[1] + 0.114 * shade[2] > 0.55
            ax.text(c, r, fmt.format(v), ha="center", va="center", fontsize=6.5,
                    color="black" if light else "white", in_layout=False)  # inside the axes
    ax.set_yticks(range(matrix.shape[0]), [group_title(r) for r in matrix.index])
    pending = _category_labels(ax, range(matrix.shape[1]),
                               [group_title(c) for c in matrix.columns], fit=False)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.spines[:].set_visible(False)
    fig.colorbar(image, ax=ax, label=label, shrink=0.85)
    return pending


def confusion_figure(matrices: dict[str, pd.DataFrame]) -> Figure:
    """Row-normalised confusion matrices of the groups side by side, shares annotated."""
    n = len(matrices)
    cols = min(2, n)
    rows = int(np.ceil(n / cols))
    size = max(len(m) for m in matrices.values())
    with matplotlib.rc_context(RC):
        fig, axes = _figure(cols * (0.42 * size + 1.9), rows * (0.4 * size + 1.2),
                            nrows=rows, ncols=cols, squeeze=False)
        pending = []
        for ax, (group, matrix) in zip(axes.flat, matrices.items(), strict=False):
            pending.append(_heatmap(ax, matrix, "share of trials", 0, 1, "{:.2f}", "Blues",
                                    "chosen fabric", "reference fabric"))
            ax.set_title(group_title(group))
        for ax in list(axes.flat)[n:]:
            ax.set_visible(False)
        _fit_labels(fig, pending)
    return fig


def learning_figure(curves: pd.DataFrame, title: str = "",
                    colours: Mapping[str, str] | None = None) -> Figure:
    """Accuracy, mean variance and entropy against round, mean line and ±SD band per strategy."""
    with matplotlib.rc_context(RC):
        fig, axes = _figure(8.4, 2.6, ncols=3)
        groups = list(dict.fromkeys(curves["group"].astype(str)))
        shades = dict(zip(groups, _colours(groups, colours), strict=True))
        for ax, (measure, label) in zip(axes, CURVE_MEASURES.items(), strict=True):
            for group in groups:
                part = curves[curves["group"] == group]
                x = part["round"].to_numpy(float)
                mean = part[f"{measure}_mean"].to_numpy(float)
                sd = part[f"{measure}_sd"].fillna(0).to_numpy(float)
                c = shades[group]
                ax.fill_between(x, mean - sd, mean + sd, color=c, alpha=0.18, linewidth=0)
                ax.plot(x, mean, color=c, label=group_title(group), linewidth=1.4,
                        marker="o" if len(x) == 1 else None, markersize=3)
            ax.set_xlabel("Round")
            ax.set_ylabel(label)
        axes[0].set_ylim(0, 1.02)
        axes[0].legend(frameon=False, fontsize=7, title="± SD shaded", title_fontsize=7)
        if title:
            fig.suptitle(title, fontsize=9)
    return fig


def classify_figure(curves: pd.DataFrame, models: Sequence[str] | None = None) -> Figure:
    """The paper's Fig. 2: training and validation accuracy against step, mean ± SD per model.

    ``models`` gives their order and so their colours (default: as ``curves`` first names
    them); the report passes the order in which the record first names them. A model's
    colour is its place in ``models``, so it keeps that colour in a figure that holds only
    some of them.
    """
    with matplotlib.rc_context(RC):
        fig, axes = _figure(6.4, 2.6, ncols=2, sharey=True)
        seen = list(dict.fromkeys(curves["model"].astype(str)))
        ranking = list(models or seen) + [m for m in seen if m not in (models or seen)]
        order = [m for m in ranking if m in seen]
        shades = {m: PALETTE[ranking.index(m) % len(PALETTE)] for m in order}
        for ax, (split, label) in zip(axes, (("train", "Training accuracy"),
                                             ("val", "Validation accuracy")), strict=True):
            for model in order:
                part = curves[(curves["model"] == model) & (curves["split"] == split)]
                x = part["step"].to_numpy(float)
                mean = part["mean"].to_numpy(float)
                sd = part["sd"].fillna(0).to_numpy(float)
                c = shades[model]
                ax.fill_between(x, mean - sd, mean + sd, color=c, alpha=0.18, linewidth=0)
                ax.plot(x, mean, color=c, label=model, linewidth=1.4)
            ax.set_xlabel("Step")
            ax.set_ylabel(label)
        axes[0].set_ylim(0, 1.02)
        axes[0].legend(frameon=False, fontsize=7, title="± SD shaded", title_fontsize=7)
    return fig


def most_touched_figure(table: pd.DataFrame,
                        colours: Mapping[str, str] | None = None) -> Figure:
    """Share of trials in which the most-touched comparison was the chosen one."""
    with matplotlib.rc_context(RC):
        fig, ax = _figure(max(3.2, 0.9 * len(table) + 1.2), 2.6)
        x = np.arange(len(table))
        share = table["share"].to_numpy(float)
        ax.bar(x, share, color=_colours(list(table["group"]), colours), width=0.65)
        for xi, s in zip(x, share, strict=True):
            if np.isfinite(s):
                ax.text(xi, s + 0.01, f"{100 * s:.1f}%", ha="center", va="bottom", fontsize=7)
        ax.set_ylim(0, 1)
        ax.set_ylabel("Most touched = chosen")
        _category_labels(ax, x, [group_title(g) for g in table["group"]])
    return fig


def power_figure(power: pd.DataFrame, alpha: float = 0.05, target: float = 0.8) -> Figure:
    """Power against the number of participants, one line per comparison and test.

    Parameters
    ----------
    power : pandas.DataFrame
        Rows of :func:`analysis.power.power_accuracy` / :func:`analysis.power.power_js`.
    alpha : float
        The significance level (drawn as a dotted line).
    target : float
        The usual target power (dashed line).
    """
    names = {"mixed": "mixed model", "mcnemar": "McNemar (clustered)", "ttest": "paired t",
             "wilcoxon": "Wilcoxon"}
    with matplotlib.rc_context(RC):
        comparisons = list(dict.fromkeys(power["comparison"].astype(str)))
        fig, axes = _figure(4.2 * len(comparisons), 2.8, ncols=len(comparisons),
                            squeeze=False)
        for ax, comparison in zip(axes.flat, comparisons, strict=True):
            part = power[power["comparison"] == comparison]
            for i, test in enumerate(dict.fromkeys(part["test"].astype(str))):
                rows = part[part["test"] == test].sort_values("n_participants")
                x = rows["n_participants"].to_numpy(float)
                y = rows["power"].to_numpy(float)
                se = rows["mc_se"].to_numpy(float)
                c = _EXTRA[i % len(_EXTRA)]
                ax.fill_between(x, y - 2 * se, y + 2 * se, color=c, alpha=0.2, linewidth=0)
                ax.plot(x, y, color=c, marker="o", markersize=2.5, linewidth=1.2,
                        label=names.get(test, test))
            ax.axhline(target, color="black", linestyle="--", linewidth=0.8)
            ax.axhline(alpha, color="black", linestyle=":", linewidth=0.8)
            ax.set_ylim(0, 1.02)
            ax.set_xlabel("Participants")
            ax.set_ylabel("Power")
            ax.set_title("Accuracy difference" if comparison == "accuracy"
                         else "Jensen–Shannon difference" if comparison == "js"
                         else comparison, fontsize=9)
            ax.legend(frameon=False, fontsize=7, title="band = ± 2 MC SE", title_fontsize=7)
    return fig
