"""The prediction's entropy over rounds per strategy (the paper's Fig. 4), from rounds records."""

from __future__ import annotations

from collections.abc import Iterator

import pandas as pd

from analysis.load import sweep_set
from analysis.report.items import Context, Plot, Table, section, titles
from analysis.report.tables import fmt_number, fmt_p
from analysis.rounds.entropy import entropy_area, entropy_by_round, entropy_differences

SHOWN_EVERY = 5
"""The Markdown/LaTeX table shows every 5th round (and the last); the CSV has all."""


def _mean_ci(mean: pd.Series, low: pd.Series, high: pd.Series, digits: int = 3) -> list[str]:
    return [f"{fmt_number(m, digits)} [{fmt_number(a, digits)}, {fmt_number(b, digits)}]"
            for m, a, b in zip(mean, low, high, strict=True)]


def _figure(part: pd.DataFrame, conf: str, colours: dict[str, str]):
    from analysis.rounds.figure import entropy_figure

    return entropy_figure(part, f"configuration: {conf}", colours=colours)


@section(75, "Entropy over rounds (the paper's Fig. 4)")
def entropy_section(ctx: Context) -> Iterator[Table | Plot]:
    """Mean entropy per round and strategy with 95 % intervals, its area and the differences."""
    records = ctx.records
    if "robot" not in set(records.trials["agent_kind"].astype(str)) or records.rounds.empty:
        return
    trials = sweep_set(records.trials)
    summary = entropy_by_round(records.rounds, trials, order=ctx.order)
    if summary.empty:
        return
    last = int(summary["round"].max())
    shown = summary[summary["round"].isin(set(range(0, last + 1, SHOWN_EVERY)) | {last})]
    yield Table(
        "entropy_rounds", "Entropy of the prediction per round and strategy",
        "Rounds records of the sweep's robot trials joined to them on (agent, trial). Per "
        "configuration, strategy and round: the mean over the trials that reached the round of "
        "the entropy (nats) of the averaged prediction, and the 95 % t interval of that mean "
        "(trials are the independent samples). Every 5th round shown; the CSV has all.",
        summary, pd.DataFrame({
            "Configuration": shown["configuration"], "Strategy": titles(shown["group"]),
            "Round": shown["round"], "Trials": shown["n_trials"],
            "Entropy, mean [95 % CI]": _mean_ci(shown["mean"], shown["ci_low"],
                                                shown["ci_high"])}))
    area = entropy_area(records.rounds, trials, order=ctx.order)
    if not area.empty:
        yield Table(
            "entropy_area", "How fast each strategy lowers the entropy",
            "Per trial, the mean entropy over rounds 1..last (lower after the same round-0 "
            "start = a faster decrease); mean over trials and its 95 % t interval. Trials "
            "with no round after round 0 (YOTO) have none.", area, pd.DataFrame({
                "Configuration": area["configuration"], "Strategy": titles(area["group"]),
                "Trials": area["n_trials"],
                "Round 0": [fmt_number(v, 3) for v in area["start"]],
                "Mean over rounds ≥ 1 [95 % CI]": _mean_ci(area["mean"], area["ci_low"],
                                                           area["ci_high"])}))
        diff = entropy_differences(records.rounds, trials, order=ctx.order)
        if not diff.empty:
            yield Table(
                "entropy_differences", "Differences between strategies in the entropy's mean",
                "Mean over rounds ≥ 1 of strategy A minus that of B (negative: A lowers the "
                "entropy faster), Welch 95 % interval and Welch t test (unpaired).", diff,
                pd.DataFrame({
                    "Configuration": diff["configuration"], "A": titles(diff["group_a"]),
                    "B": titles(diff["group_b"]), "Trials A / B": [
                        f"{a} / {b}" for a, b in zip(diff["n_a"], diff["n_b"], strict=True)],
                    "A − B [95 % CI]": _mean_ci(diff["diff"], diff["ci_low"], diff["ci_high"]),
                    "p": [fmt_p(p) for p in diff["p_val"]]}))
    for conf in sorted(summary["configuration"].astype(str).unique()):
        part = summary[summary["configuration"].astype(str) == conf]
        slug = "".join(ch if ch.isalnum() else "-" for ch in conf)
        yield Plot(
            f"entropy_rounds_{slug}", f"Entropy over rounds — configuration '{conf}'",
            "Line = mean over trials; shaded band = 95 % t interval of the mean.",
            lambda part=part, conf=conf: _figure(part, conf, ctx.colours))
