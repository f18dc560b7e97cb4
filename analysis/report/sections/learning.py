"""Learning curves of the sweep's robot runs: accuracy, variance and entropy per round."""

from __future__ import annotations

from collections.abc import Iterator

import pandas as pd

from analysis.learning import learning_curves
from analysis.load import sweep_set
from analysis.report.items import Context, Plot, Table, figures, mean_sd, section, titles
from analysis.report.tables import fmt_number

SHOWN_EVERY = 5
"""The Markdown/LaTeX table shows every 5th round (and the last); the CSV has all."""


@section(70, "Learning curves")
def learning_section(ctx: Context) -> Iterator[Table | Plot]:
    """The curves of every configuration and strategy, a table and one figure per configuration."""
    records = ctx.records
    if "robot" not in set(records.trials["agent_kind"].astype(str)):
        return
    if records.rounds.empty:
        ctx.notes.append("No rounds records: learning curves are left out.")
        return
    curves = learning_curves(records.rounds, sweep_set(records.trials), order=ctx.order)
    if curves.empty:
        ctx.notes.append("No rounds records belong to the sweep's robot trials: learning curves "
                         "are left out.")
        return
    last = int(curves["round"].max())
    shown_rounds = sorted(set(range(0, last + 1, SHOWN_EVERY)) | {last})
    part = curves[curves["round"].isin(shown_rounds)]
    display = pd.DataFrame({
        "Configuration": part["configuration"], "Strategy": titles(part["group"]),
        "Round": part["round"], "Agents": part["n_units"], "Trials": part["n_trials"],
        "Accuracy": [mean_sd(m, s) for m, s in zip(part["accuracy_mean"], part["accuracy_sd"],
                                                   strict=True)],
        "Mean variance": [f"{fmt_number(m, 4)} ± {fmt_number(s, 4)}" for m, s in
                          zip(part["variance_mean"], part["variance_sd"], strict=True)],
        "Entropy (nats)": [f"{fmt_number(m, 3)} ± {fmt_number(s, 3)}" for m, s in
                           zip(part["entropy_mean"], part["entropy_sd"], strict=True)]})
    yield Table(
        "learning_curves", "Learning curves (every 5th round shown; the CSV has all)",
        "Rounds records joined to their trials on (agent, trial). Per run: mean over its trials "
        "of correct, of the mean of var_1..var_4, and of entropy at each round; then mean ± SD "
        "(ddof = 1) across runs. Trials that stopped earlier do not count in later rounds.",
        curves, display)
    for conf in sorted(curves["configuration"].astype(str).unique()):
        part = curves[curves["configuration"] == conf]
        slug = "".join(ch if ch.isalnum() else "-" for ch in conf)
        yield Plot(
            f"learning_curves_{slug}", f"Learning curves — configuration '{conf}'",
            "Line = mean across runs, shaded band = ± SD across runs.",
            lambda part=part, conf=conf: figures().learning_figure(
                part, f"configuration: {conf}", colours=ctx.colours), weight=2.0)
