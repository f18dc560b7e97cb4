"""Confusion over fabrics: per group, which fabric was chosen for which reference."""

from __future__ import annotations

from collections.abc import Iterator

from analysis.accuracy import confusion_matrix, fabric_accuracy
from analysis.groups import group_title
from analysis.report.items import Context, Plot, Table, figures, section, titles
from analysis.report.tables import fmt_percent
from protocols.records import COMPARISONS


@section(50, "Confusion over fabrics")
def confusion_section(ctx: Context) -> Iterator[Table | Plot]:
    """A confusion matrix per group, their figure, and the accuracy per reference fabric."""
    comp = ctx.comparison
    fabrics = sorted(set(comp["reference"].astype(str)).union(
        *[set(comp[c].astype(str)) for c in COMPARISONS]))
    normalised = {}
    for group in ctx.groups(comp["group"].astype(str).unique()):
        part = comp[comp["group"] == group]
        counts = confusion_matrix(part, fabrics)
        normalised[group] = confusion_matrix(part, fabrics, normalize=True)
        unanswered = int(part["response"].isna().sum())
        shown = counts.copy()
        shown.index.name = "reference \\ chosen"
        yield Table(
            f"confusion_{group}", f"Confusion matrix — {group_title(group)}",
            "Rows = reference fabric, columns = fabric on the chosen platform; cells = number "
            "of trials" + (f" ({unanswered} unanswered trials left out)." if unanswered
                           else "."), counts.rename_axis("reference"), shown, index=True)
    yield Plot(
        "confusion", "Confusion matrices (row-normalised)",
        "Cell = share of the trials with that reference fabric in which the fabric of the "
        "chosen platform was that column's fabric; the diagonal is per-fabric accuracy.",
        lambda: figures().confusion_figure(normalised), weight=2.0 * len(normalised))
    fab = fabric_accuracy(comp, order=ctx.order)
    shown = fab.map(lambda v: fmt_percent(v, 1))
    shown.columns = titles(list(fab.columns))
    shown.index.name = "Reference fabric"
    yield Table(
        "fabric_accuracy", "Accuracy per reference fabric",
        "Share of the group's trials with that reference fabric answered correctly (pooled).",
        fab.rename_axis("reference"), shown, index=True)
