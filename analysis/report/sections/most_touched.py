"""Most-touched object: is the comparison touched most the one chosen?"""

from __future__ import annotations

from collections.abc import Iterator

import pandas as pd

from analysis.most_touched import most_touched
from analysis.report.items import Context, Plot, Table, figures, section, titles
from analysis.report.tables import fmt_number, fmt_percent

_RULES = {"fractional": "a trial whose top count is shared by k comparisons earns 1/k when "
                        "the response is one of them",
          "any": "a tie earns full credit when the response is among the tied comparisons",
          "none": "a tied trial earns no credit",
          "exclude": "tied trials are left out"}


@section(40, "Most-touched object")
def most_touched_section(ctx: Context) -> Iterator[Table | Plot]:
    """The share of trials whose most-touched comparison is the response, per group."""
    if ctx.records.touches.empty:  # said by the dwell section
        return
    table = most_touched(ctx.comparison, ctx.records.touches, tie=ctx.tie, order=ctx.order)
    shown = pd.DataFrame({"Group": titles(table["group"]), "Trials": table["n_trials"],
                          "Tied": table["n_tied"],
                          "Credit": [fmt_number(v, 2) for v in table["credit"]],
                          "Most touched = chosen": [fmt_percent(v) for v in table["share"]]})
    yield Table(
        "most_touched", "Most-touched comparison is the chosen one",
        "Most-touched = the comparison (1–4) with the most touch records in the trial; share "
        f"of trials where it is the response. Tie rule '{ctx.tie}': {_RULES[ctx.tie]}. Trials "
        "without touch records are left out; a trial without a response earns nothing.",
        table, shown)
    yield Plot(
        "most_touched", "Most-touched comparison = chosen", "Share per group (tie rule above).",
        lambda: figures().most_touched_figure(table, colours=ctx.colours))
