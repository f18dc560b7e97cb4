"""Dwell distributions per group and the Jensen–Shannon distances between agents."""

from __future__ import annotations

from collections.abc import Iterator

import pandas as pd

from analysis.dwell import (
    DWELL_COLUMNS,
    cluster_order,
    dwell_distributions,
    js_inter_participant,
    js_matrix,
    js_participant_strategy,
    js_per_participant,
    js_sites,
    js_strategy_strategy,
)
from analysis.groups import (
    HUMANS,
    LEGIBLE_AGENTS,
    PARTICIPANT_GROUPS,
    group_title,
    is_participant,
)
from analysis.report.items import Context, Plot, Table, figures, section, titles
from analysis.report.tables import fmt_number, fmt_percent

_HOW_JS = ("Jensen–Shannon distance (base 2, in [0, 1]; float64, divergence clipped at 0 so "
           "near-identical distributions give 0, not NaN) between the dwell distributions "
           "of two trials, averaged over {pairs}.")
_OBJECT_NAMES = ["reference (0)", "comparison 1", "comparison 2", "comparison 3",
                 "comparison 4"]


def _js_display(matrix: pd.DataFrame) -> pd.DataFrame:
    shown = matrix.map(lambda v: fmt_number(v, 3))
    shown.columns = titles(list(matrix.columns))
    shown.index = titles(list(matrix.index))
    return shown


def _heatmap(matrix: pd.DataFrame, fmt: str = "{:.2f}"):
    return lambda: figures().heatmap_figure(matrix, "JS distance", vmin=0, fmt=fmt)


@section(30, "Dwell distributions and Jensen–Shannon distances")
def dwell_section(ctx: Context) -> Iterator[Table | Plot]:
    """Mean dwell per group; JS between participants, to each strategy, between strategies."""
    records, comp, notes = ctx.records, ctx.comparison, ctx.notes
    if records.touches.empty:
        notes.append("No touch records: dwell distributions, Jensen–Shannon distances and the "
                     "most-touched object are left out.")
        return
    excluded = comp["group"].astype(str).str.lower().isin([e.lower() for e in ctx.js_exclude])
    if excluded.any():
        notes.append("Jensen–Shannon distances leave out "
                     + ", ".join(titles(sorted(set(comp.loc[excluded, "group"].astype(str)))))
                     + " (it does not explore; as in the paper).")
    dwell = dwell_distributions(comp[~excluded], records.touches)
    empty = dwell[DWELL_COLUMNS[0]].isna()
    if empty.all():
        notes.append("No touch records with a duration: dwell distributions, Jensen–Shannon "
                     "distances and the most-touched object are left out.")
        return
    if empty.any():
        notes.append(f"{int(empty.sum())} trial(s) without touches (or with 0 s in total) are "
                     "left out of the dwell distributions.")
    mean_dwell = dwell[~empty].groupby("group")[DWELL_COLUMNS].mean()
    mean_dwell = mean_dwell.reindex(ctx.groups(mean_dwell.index))
    mean_dwell.columns = _OBJECT_NAMES
    shown = mean_dwell.map(lambda v: fmt_percent(v, 1))
    shown.index = titles(list(mean_dwell.index))
    shown.index.name = "Group"
    yield Table(
        "dwell_by_group", "Mean dwell distribution per group",
        "Per trial, total touch duration on each object divided by the trial's total touch "
        "duration; averaged over the group's trials.", mean_dwell.rename_axis("group"), shown,
        index=True)
    yield from _participant_tables(ctx, dwell)
    ss = js_strategy_strategy(dwell)
    if ss.empty:
        notes.append("Fewer than two robot strategies with touches: no strategy × strategy "
                     "distances.")
        return
    strategies = ctx.groups(sorted(set(ss["row"]) | set(ss["col"])))
    m = js_matrix(ss, rows=strategies, cols=strategies)
    yield Table(
        "js_strategy_strategy", "Jensen–Shannon distance between strategies",
        _HOW_JS.format(pairs="pairs of trials with the same design trial matched to the "
                       "same participant"), ss, _js_display(m), index=True)
    yield Plot("js_strategy_strategy", "Strategy × strategy Jensen–Shannon distance",
               "Cell = mean distance over shared trials.", _heatmap(m, "{:.3f}"))


def _participant_tables(ctx: Context, dwell: pd.DataFrame) -> Iterator[Table | Plot]:
    """Per participant group: distances between its participants and to each strategy."""
    inter_all = js_inter_participant(dwell)
    ps_all = js_participant_strategy(dwell)
    people_of = dwell[is_participant(dwell)].groupby("group")["unit"].agg(
        lambda u: sorted(set(u.astype(str))))
    if inter_all.empty:
        ctx.notes.append("Fewer than two participants with touches: no inter-participant "
                         "distances.")
    if ps_all.empty:
        ctx.notes.append("No participant and robot trials to pair: no participant × strategy "
                         "distances.")
    for group in [g for g in PARTICIPANT_GROUPS if g in people_of.index]:
        who = group_title(group)
        inter_name, ps_name = (("js_inter_participant", "js_participant_strategy")
                               if group == HUMANS else
                               (f"js_inter_{group}", f"js_{group}_strategy"))
        inter = inter_all[inter_all["row"].isin(people_of[group])]
        if not inter.empty:
            yield from _inter_participant(ctx, inter, inter_name, who)
        ps = ps_all[ps_all["row"].isin(people_of[group])]
        if not ps.empty:
            yield from _participant_strategy(ctx, ps, ps_name, who)


_HOW_INTER = _HOW_JS.format(pairs="the pairs of their trials with the same design trial (a "
                            "trial is never paired with itself, so the diagonal is empty)")


def _inter_participant(ctx: Context, inter: pd.DataFrame, name: str,
                       who: str) -> Iterator[Table | Plot]:
    """The distances between the participants of one group: matrix, or summary when large."""
    people = sorted(set(inter["row"]) | set(inter["col"]))
    m = js_matrix(inter, rows=people, cols=people)
    overall = float(inter.loc[inter["row"] != inter["col"], "mean"].mean())
    title = f"Jensen–Shannon distance between participants ({who})"
    if len(people) <= LEGIBLE_AGENTS:
        with_mean = pd.concat([m, m.mean(axis=0).to_frame("mean over other "
                                                           "participants").T])
        yield Table(
            name, title, _HOW_INTER + f" Last row = each participant's mean distance to the "
            f"others; over all pairs {fmt_number(overall, 3)}.",
            inter, _js_display(with_mean), index=True)
        yield Plot(name, f"Inter-participant Jensen–Shannon distance ({who})",
                   "Cell = mean distance over shared design trials; 0 = identical time "
                   "allocation.", _heatmap(m))
    else:
        summary = js_per_participant(inter)
        shown = _with_site(ctx, pd.DataFrame({
            "Participant": summary["participant"], "Others": summary["n_others"],
            "Mean": [fmt_number(v, 3) for v in summary["mean"]],
            "SD": [fmt_number(v, 3) for v in summary["sd"]],
            "Min": [fmt_number(v, 3) for v in summary["min"]],
            "Max": [fmt_number(v, 3) for v in summary["max"]],
            "Trial pairs": summary["n_pairs"]}), summary["participant"])
        yield Table(
            name, title, _HOW_INTER + f" {len(people)} participants are more than a table "
            f"can show pair by pair ({LEGIBLE_AGENTS}): each row summarises one "
            "participant's mean distances to the others (how many, their mean, SD, "
            f"minimum and maximum); over all pairs {fmt_number(overall, 3)}. The CSV holds "
            "every pair (row, col, mean, sd, n_pairs).", inter, shown)
        order = cluster_order(m)
        ordered = m.loc[order, order]
        sites = ctx.site_of(people)
        yield Plot(
            name, f"Inter-participant Jensen–Shannon distance ({who})",
            f"Left: the {len(people)} × {len(people)} matrix (no numbers: the CSV has them), "
            "participants ordered by average-linkage clustering of their distances, so "
            "participants who spread their touches alike sit together"
            + (", the strip beside it each one's site" if sites else "")
            + ". Right: the distances of all pairs of participants"
            + (" (within a site and between sites apart)" if sites else "")
            + " and, as ticks, each participant's mean distance to the others.",
            lambda: figures().distance_overview_figure(ordered, "JS distance",
                                                       "participants (clustered)", sites),
            weight=2.0)
    sites = ctx.site_of(people)
    if sites:
        between = js_sites(inter, sites)
        matrix = js_matrix(between, rows=list(ctx.sites), cols=list(ctx.sites))
        counts = js_matrix(between, value="n_pairs", rows=list(ctx.sites),
                           cols=list(ctx.sites))
        shown = matrix.map(lambda v: fmt_number(v, 3)).astype(object)
        for r in matrix.index:
            for c in matrix.columns:
                if pd.notna(counts.loc[r, c]):
                    shown.loc[r, c] = f"{shown.loc[r, c]} ({int(counts.loc[r, c])})"
        shown.index.name = "Site"
        yield Table(
            f"{name}_sites", f"Jensen–Shannon distance within and between sites ({who})",
            "Mean over pairs of participants (in brackets: how many pairs) of their mean "
            "distance over the layouts they share (a design trial, unless the sites ran it "
            "with different fabrics: then each site's is its own): on the diagonal, two "
            "participants of the same site; off it, one of each site. A site whose "
            "participants spread their touches unlike the others shows as a row larger off "
            "the diagonal than on it.",
            between, shown, index=True)


def _participant_strategy(ctx: Context, ps: pd.DataFrame, name: str,
                          who: str) -> Iterator[Table | Plot]:
    """Each participant's distance to each strategy: a heatmap, or a strip per strategy."""
    people = sorted(set(ps["row"]))
    m = js_matrix(ps, rows=people, order=ctx.order)
    with_mean = pd.concat([m, m.mean(axis=0).to_frame("mean over participants").T])
    yield Table(
        name, f"Jensen–Shannon distance of each participant ({who}) to each strategy",
        _HOW_JS.format(pairs="the participant's trials and the robot trials matched "
                       "to that participant with the same design trial (unmatched "
                       "robot trials: the same design trial); last row = mean over "
                       "participants"),
        ps, _js_display(with_mean), index=True)
    if len(people) <= LEGIBLE_AGENTS:
        yield Plot(name, f"Participant ({who}) × strategy Jensen–Shannon distance",
                   "Cell = a participant's mean distance to a strategy over shared "
                   "trials.", _heatmap(m))
        return
    strategies = list(m.columns)
    long = ps.assign(col=ps["col"].astype(str))
    yield Plot(
        name, f"Participant ({who}) × strategy Jensen–Shannon distance",
        f"Dot = one of the {len(people)} participants' mean distance to the strategy over "
        "shared trials; box = quartiles and median, whiskers = range, diamond = mean over "
        "participants (the table's last row).",
        lambda: figures().strip_figure(long, "col", "mean", "JS distance", order=strategies,
                                       colours=ctx.colours,
                                       titles={s: group_title(s) for s in strategies},
                                       ylim=(0, 1)))


def _with_site(ctx: Context, shown: pd.DataFrame, participants: pd.Series) -> pd.DataFrame:
    """``shown`` with a Site column after its first when the records come from several sites."""
    sites = ctx.site_of(participants)
    if not sites:
        return shown
    return shown.assign(Site=[sites.get(str(p), "") for p in participants]).iloc[
        :, [0, len(shown.columns), *range(1, len(shown.columns))]]
