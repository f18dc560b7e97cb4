"""Touches: per design trial (participants), per trial by group, and the touch source used."""

from __future__ import annotations

from collections.abc import Iterator

import pandas as pd

from analysis.report.items import Context, Plot, Table, figures, section, titles
from analysis.report.tables import fmt_number
from analysis.sources import touch_source_summary
from analysis.touches import touch_counts_check, touches_distribution, touches_per_trial
from protocols.records import INITIAL_TOUCHES

_RULES = {"prefer-video": "its video-coded touches when it has any, else its live-coded ones",
          "video": "only its video-coded touches", "live": "only its live-coded touches"}


@section(20, "Touches")
def touches_section(ctx: Context) -> Iterator[Table | Plot]:
    """Touches per design trial of each kind of participant, per trial by group, and sources."""
    records = ctx.records
    kinds = [k for k in ("human", "simulated") if (records.trials["agent_kind"] == k).any()]
    if not kinds:
        ctx.notes.append("No participant trials with a design trial: touches per design trial "
                         "left out.")
    for kind in kinds:
        tpt = touches_per_trial(records.trials, kind=kind)
        if tpt.empty:
            continue
        who = "humans" if kind == "human" else "simulated participants"
        suffix = "" if kind == "human" else "_simulated"
        yield Table(
            f"touches_per_trial{suffix}", f"Touches per design trial ({who})",
            "n_touches of each participant's trial of that design trial (the mean if met "
            "twice), then mean, SD (ddof = 1) and standard error SD/√n across participants.",
            tpt, pd.DataFrame({
                "Design trial": tpt["design_trial"], "Participants": tpt["n_participants"],
                "Mean": [fmt_number(v, 2) for v in tpt["mean"]],
                "SE": [fmt_number(v, 2) for v in tpt["se"]],
                "SD": [fmt_number(v, 2) for v in tpt["sd"]],
                "Min": [fmt_number(v, 0) for v in tpt["min"]],
                "Max": [fmt_number(v, 0) for v in tpt["max"]]}))
        yield Plot(
            f"touches_per_trial{suffix}", f"Touches per design trial ({who})",
            "Bar = mean touches across participants, whisker = standard error; dotted = the "
            "five touches of one visit to every object.",
            lambda tpt=tpt: figures().touches_per_trial_figure(tpt, INITIAL_TOUCHES))
    dist = touches_distribution(ctx.comparison, order=ctx.order)
    display = dist.copy()
    display["group"] = titles(dist["group"])
    for c in ("mean", "sd", "median"):
        display[c] = [fmt_number(v, 2) for v in dist[c]]
    display = display.rename(columns={"group": "Group", "n_trials": "Trials", "mean": "Mean",
                                      "sd": "SD", "median": "Median", "min": "Min",
                                      "max": "Max"})
    display.columns = [str(c) if not isinstance(c, int) else f"{c} touches"
                       for c in display.columns]
    yield Table(
        "touches_distribution", "Touches per trial, by group",
        "n_touches of the comparison-set trials (the initial five included): summary and the "
        "number of trials with each count.", dist, display)
    yield Plot(
        "touches_distribution", "Distribution of touches per trial",
        "Share of each group's trials that used each number of touches.",
        lambda: figures().touches_distribution_figure(dist, colours=ctx.colours))
    if len(records.touch_sources):
        summary = touch_source_summary(records.touch_sources, records.trials, order=ctx.order)
        per_trial = records.touch_sources.rename(columns={"used": "source_used"})
        yield Table(
            "touch_sources", "Touch source used per trial",
            f"Every touch-based number (dwell, Jensen–Shannon, most-touched) uses one source "
            f"per trial (--touches {records.touch_rule}): {_RULES[records.touch_rule]}; robot "
            "trials their robot touches. Trials by the source used, and how many carried both "
            "live and video touches (one coding used, never both). The CSV lists every trial.",
            per_trial, pd.DataFrame({
                "Group": titles(summary["group"]), "Trials": summary["n_trials"],
                "Video": summary["video"], "Live": summary["live"],
                "Robot": summary["robot"], "None": summary["none"],
                "Live and video": summary["both"]}))
    bad = touch_counts_check(records.trials, records.touches)
    if len(bad):
        first = bad.iloc[0]
        ctx.notes.append(
            f"{len(bad)} trial(s) have n_touches different from their number of touch "
            f"records (first: agent {first['agent']}, session {first['session']}, "
            f"trial {first['trial']}: {first['n_touches']} vs {first['recorded']}); "
            "tables use n_touches, dwell and most-touched use the touch records.")
