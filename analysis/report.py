"""``tart analyze``: every table and figure from a data folder, and one ``report.html``.

:func:`build_report` computes everything in memory (reading and checking all
records first, so a bad record stops it before anything is written);
:func:`write_report` writes the tables (CSV, Markdown, LaTeX), the figures
(PNG, PDF) and the HTML into a temporary folder beside ``out`` and renames it
into place, so ``out`` is either the old report or the new one, never half.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from analysis.accuracy import accuracy, participant_accuracy
from analysis.confusion import confusion_matrix, fabric_accuracy
from analysis.dwell import (
    DWELL_COLUMNS,
    dwell_distributions,
    js_inter_participant,
    js_matrix,
    js_participant_strategy,
    js_strategy_strategy,
)
from analysis.learning import learning_curves
from analysis.load import (
    HUMANS,
    PARTICIPANT_GROUPS,
    Records,
    comparison_set,
    group_order,
    group_title,
    is_participant,
    load_records,
    sweep_set,
)
from analysis.most_touched import most_touched
from analysis.sources import touch_source_summary
from analysis.stats import cochran_strategies, mcnemar_vs_humans, paired_participants
from analysis.tables import fmt_number, fmt_p, fmt_percent, to_csv, to_latex, to_markdown
from analysis.touches import touch_counts_check, touches_distribution, touches_per_trial
from protocols import TartError, __version__, find_records
from protocols.atomic import staged_directory

__all__ = ["Plot", "Report", "Table", "analyze", "build_report", "write_report"]


@dataclass
class Table:
    """A table of the report: raw numbers for CSV, formatted cells for Markdown/LaTeX/HTML."""

    name: str
    title: str
    how: str
    data: pd.DataFrame
    display: pd.DataFrame
    index: bool = False


@dataclass
class Plot:
    """A figure of the report, drawn only when figures are asked for."""

    name: str
    title: str
    how: str
    draw: Callable[[], object]


@dataclass
class Section:
    title: str
    items: list[Table | Plot] = field(default_factory=list)


@dataclass
class Report:
    """Everything ``tart analyze`` shows, in order, with the notes on what was left out."""

    data_dir: str
    sections: list[Section]
    notes: list[str]
    summary: list[str]


def _pm(mean: float, sd: float) -> str:
    return f"{fmt_percent(mean)} ± {fmt_percent(sd)}"


def _titles(groups: Sequence[str]) -> list[str]:
    return [group_title(g) for g in groups]


# --- sections -----------------------------------------------------------------------------

def _accuracy_section(records: Records, comp: pd.DataFrame, conf: str | None,
                      notes: list[str]) -> Section:
    section = Section("Accuracy")
    acc = accuracy(comp)
    where = f"robot trials of configuration '{conf}'" if conf else "no robot trials"
    table2 = pd.DataFrame(
        [[_pm(m, s) for m, s in zip(acc["mean"], acc["sd"], strict=True)],
         [f"{fmt_percent(lo)} – {fmt_percent(hi)}"
          for lo, hi in zip(acc["ci_low"], acc["ci_high"], strict=True)],
         [fmt_p(p) for p in acc["p_val"]],
         [f"{u} / {n}" for u, n in zip(acc["n_units"], acc["n_trials"], strict=True)]],
        columns=_titles(acc["group"]),
        index=["Accuracy (mean ± SD)", "Wilson 95 % CI", "Binomial p vs 0.25",
               "Agents / trials"])
    section.items.append(Table(
        "table2_accuracy", "Table II — accuracy of participants and robot strategies",
        "Mean over agents of each agent's share of correct trials ± SD across agents "
        "(ddof = 1; a robot run matched to a participant counts as one agent per participant); "
        "Wilson 95 % interval and exact two-sided binomial test against 0.25 over the "
        f"group's pooled trials. Participants: every trial of a human (Humans) or of a "
        "simulated participant (Simulated participants, model-made, never pooled with "
        f"humans); robots: the {where}"
        + (", matched trials only when there are any." if conf else ".")
        + " Robot agents and trials count independent trajectories: a robot trial that "
        "replays one already counted (same seeds, layout and strategy) is counted once.",
        acc, table2, index=True))
    section.items.append(Plot(
        "accuracy", "Accuracy per group",
        "Bar = mean over agents; whisker = Wilson 95 % CI of the pooled trials; dashed = chance.",
        lambda: _figures().accuracy_figure(acc)))

    sweep = sweep_set(records.trials)
    if sweep.empty:
        notes.append("No robot trials: Table I (configurations × strategies) is left out.")
    else:
        acc1 = accuracy(sweep, group=["configuration", "group"])
        strategies = group_order(acc1["group"].astype(str).tolist())
        confs = sorted(acc1["configuration"].astype(str).unique())
        cells = {(c, g): _pm(m, s) for c, g, m, s in zip(
            acc1["configuration"].astype(str), acc1["group"].astype(str), acc1["mean"],
            acc1["sd"], strict=True)}
        table1 = pd.DataFrame([[cells.get((c, g), "–") for g in strategies] for c in confs],
                              index=confs, columns=_titles(strategies))
        table1.index.name = "Configuration"
        which = ("robot trials not matched to a participant" if
                 sweep["matched_to"].isna().all() else "all robot trials (all are matched)")
        section.items.append(Table(
            "table1_configurations", "Table I — accuracy per configuration and strategy",
            "Mean ± SD across agents (robot runs) of each run's share of correct trials, "
            f"over the {which}, grouped by the configuration named in each run's trials "
            "sidecar ('default' when it names none).", acc1, table1, index=True))

    full = acc.copy()
    full_display = pd.DataFrame({
        "Group": _titles(acc["group"]), "Agents": acc["n_units"], "Trials": acc["n_trials"],
        "Correct": acc["n_correct"], "Mean ± SD": [_pm(m, s) for m, s in
                                                  zip(acc["mean"], acc["sd"], strict=True)],
        "Pooled": [fmt_percent(v) for v in acc["pooled"]],
        "Wilson 95 % CI": [f"{fmt_percent(a)} – {fmt_percent(b)}"
                           for a, b in zip(acc["ci_low"], acc["ci_high"], strict=True)],
        "Clopper–Pearson 95 % CI": [f"{fmt_percent(a)} – {fmt_percent(b)}"
                                    for a, b in zip(acc["cp_low"], acc["cp_high"],
                                                    strict=True)],
        "Binomial p": [fmt_p(p) for p in acc["p_val"]]})
    section.items.append(Table(
        "accuracy_groups", "Accuracy per group, in full",
        "As Table II, with the counts, the pooled share (correct / trials) and the exact "
        "Clopper–Pearson interval beside the Wilson one.", full, full_display))

    parts = participant_accuracy(records.trials)
    if parts.empty:
        notes.append("No participant trials: the per-participant table is left out.")
    else:
        section.items.append(Table(
            "accuracy_participants", "Accuracy per participant",
            "Share of the participant's trials answered correctly, Wilson 95 % CI, exact "
            "binomial test against 0.25, and the mean touches per trial. Kind: a person "
            "(human) or a simulated participant (tart simulate participants).", parts,
            pd.DataFrame({
                "Participant": parts["participant"], "Kind": parts["kind"],
                "Trials": parts["n_trials"],
                "Correct": parts["n_correct"],
                "Accuracy": [fmt_percent(v) for v in parts["accuracy"]],
                "Wilson 95 % CI": [f"{fmt_percent(a)} – {fmt_percent(b)}" for a, b in
                                   zip(parts["ci_low"], parts["ci_high"], strict=True)],
                "Binomial p": [fmt_p(p) for p in parts["p_val"]],
                "Touches / trial": [fmt_number(v, 2) for v in parts["mean_touches"]]})))
    return section


def _touches_section(records: Records, comp: pd.DataFrame, notes: list[str]) -> Section:
    section = Section("Touches")
    kinds = [k for k in ("human", "simulated") if (records.trials["agent_kind"] == k).any()]
    if not kinds:
        notes.append("No participant trials with a design trial: touches per design trial "
                     "left out.")
    for kind in kinds:
        tpt = touches_per_trial(records.trials, kind=kind)
        if tpt.empty:
            continue
        who = "humans" if kind == "human" else "simulated participants"
        suffix = "" if kind == "human" else "_simulated"
        section.items.append(Table(
            f"touches_per_trial{suffix}", f"Touches per design trial ({who})",
            "n_touches of each participant's trial of that design trial (the mean if met "
            "twice), then mean, SD (ddof = 1) and standard error SD/√n across participants.",
            tpt, pd.DataFrame({
                "Design trial": tpt["design_trial"], "Participants": tpt["n_participants"],
                "Mean": [fmt_number(v, 2) for v in tpt["mean"]],
                "SE": [fmt_number(v, 2) for v in tpt["se"]],
                "SD": [fmt_number(v, 2) for v in tpt["sd"]],
                "Min": [fmt_number(v, 0) for v in tpt["min"]],
                "Max": [fmt_number(v, 0) for v in tpt["max"]]})))
        section.items.append(Plot(
            f"touches_per_trial{suffix}", f"Touches per design trial ({who})",
            "Bar = mean touches across participants, whisker = standard error; dotted = the "
            "five touches of one visit to every object.",
            lambda tpt=tpt: _figures().touches_per_trial_figure(tpt)))
    dist = touches_distribution(comp)
    display = dist.copy()
    display["group"] = _titles(dist["group"])
    for c in ("mean", "sd", "median"):
        display[c] = [fmt_number(v, 2) for v in dist[c]]
    display = display.rename(columns={"group": "Group", "n_trials": "Trials", "mean": "Mean",
                                      "sd": "SD", "median": "Median", "min": "Min",
                                      "max": "Max"})
    display.columns = [str(c) if not isinstance(c, int) else f"{c} touches"
                       for c in display.columns]
    section.items.append(Table(
        "touches_distribution", "Touches per trial, by group",
        "n_touches of the comparison-set trials (the initial five included): summary and the "
        "number of trials with each count.", dist, display))
    section.items.append(Plot(
        "touches_distribution", "Distribution of touches per trial",
        "Share of each group's trials that used each number of touches.",
        lambda: _figures().touches_distribution_figure(dist)))
    if len(records.touch_sources):
        summary = touch_source_summary(records.touch_sources, records.trials)
        per_trial = records.touch_sources.rename(columns={"used": "source_used"})
        rule = {"prefer-video": "its video-coded touches when it has any, else its live-coded "
                                "ones",
                "video": "only its video-coded touches", "live": "only its live-coded "
                                                                 "touches"}[records.touch_rule]
        section.items.append(Table(
            "touch_sources", "Touch source used per trial",
            f"Every touch-based number (dwell, Jensen–Shannon, most-touched) uses one source "
            f"per trial (--touches {records.touch_rule}): {rule}; robot trials their robot "
            "touches. Trials by the source used, and how many carried both live and video "
            "touches (one coding used, never both). The CSV lists every trial.",
            per_trial, pd.DataFrame({
                "Group": _titles(summary["group"]), "Trials": summary["n_trials"],
                "Video": summary["video"], "Live": summary["live"],
                "Robot": summary["robot"], "None": summary["none"],
                "Live and video": summary["both"]})))
    bad = touch_counts_check(records.trials, records.touches)
    if len(bad):
        first = bad.iloc[0]
        notes.append(f"{len(bad)} trial(s) have n_touches different from their number of touch "
                     f"records (first: agent {first['agent']}, session {first['session']}, "
                     f"trial {first['trial']}: {first['n_touches']} vs {first['recorded']}); "
                     "tables use n_touches, dwell and most-touched use the touch records.")
    return section


def _js_display(matrix: pd.DataFrame) -> pd.DataFrame:
    shown = matrix.map(lambda v: fmt_number(v, 3))
    shown.columns = _titles(list(matrix.columns))
    shown.index = _titles(list(matrix.index))
    return shown


def _dwell_section(records: Records, comp: pd.DataFrame, exclude: Sequence[str],
                   notes: list[str]) -> Section:
    section = Section("Dwell distributions and Jensen–Shannon distances")
    excluded = comp["group"].astype(str).str.lower().isin([e.lower() for e in exclude])
    if excluded.any():
        notes.append("Jensen–Shannon distances leave out "
                     + ", ".join(_titles(sorted(set(comp.loc[excluded, "group"].astype(str)))))
                     + " (it does not explore; as in the paper).")
    dwell = dwell_distributions(comp[~excluded], records.touches)
    empty = dwell[DWELL_COLUMNS[0]].isna()
    if empty.all():
        notes.append("No touch records with a duration: dwell distributions, Jensen–Shannon "
                     "distances and the most-touched object are left out.")
        return section
    if empty.any():
        notes.append(f"{int(empty.sum())} trial(s) without touches (or with 0 s in total) are "
                     "left out of the dwell distributions.")
    mean_dwell = dwell[~empty].groupby("group")[DWELL_COLUMNS].mean()
    mean_dwell = mean_dwell.reindex(group_order(list(mean_dwell.index)))
    mean_dwell.columns = ["reference (0)", "comparison 1", "comparison 2", "comparison 3",
                          "comparison 4"]
    shown = mean_dwell.map(lambda v: fmt_percent(v, 1))
    shown.index = _titles(list(mean_dwell.index))
    shown.index.name = "Group"
    section.items.append(Table(
        "dwell_by_group", "Mean dwell distribution per group",
        "Per trial, total touch duration on each object divided by the trial's total touch "
        "duration; averaged over the group's trials.", mean_dwell.rename_axis("group"), shown,
        index=True))
    how_js = ("Jensen–Shannon distance (base 2, in [0, 1]; float64, divergence clipped at 0 so "
              "near-identical distributions give 0, not NaN) between the dwell distributions "
              "of two trials, averaged over {pairs}.")
    inter_all = js_inter_participant(dwell)
    ps_all = js_participant_strategy(dwell)
    people_of = dwell[is_participant(dwell)].groupby("group")["unit"].agg(
        lambda u: sorted(set(u.astype(str))))
    groups = [g for g in PARTICIPANT_GROUPS if g in people_of.index]
    if inter_all.empty:
        notes.append("Fewer than two participants with touches: no inter-participant "
                     "distances.")
    if ps_all.empty:
        notes.append("No participant and robot trials to pair: no participant × strategy "
                     "distances.")
    for group in groups:
        who = group_title(group)
        inter_name, ps_name = (("js_inter_participant", "js_participant_strategy")
                               if group == HUMANS else
                               (f"js_inter_{group}", f"js_{group}_strategy"))
        inter = inter_all[inter_all["row"].isin(people_of[group])]
        if not inter.empty:
            people = sorted(set(inter["row"]) | set(inter["col"]))
            m = js_matrix(inter, rows=people, cols=people)
            with_mean = pd.concat([m, m.mean(axis=0).to_frame("mean over other "
                                                               "participants").T])
            overall = float(inter.loc[inter["row"] != inter["col"], "mean"].mean())
            section.items.append(Table(
                inter_name, f"Jensen–Shannon distance between participants ({who})",
                how_js.format(pairs="the pairs of their trials with the same design trial (a "
                              "trial is never paired with itself, so the diagonal is empty)")
                + f" Last row = each participant's mean distance to the others; over all "
                  f"pairs {fmt_number(overall, 3)}.",
                inter, _js_display(with_mean), index=True))
            section.items.append(Plot(
                inter_name, f"Inter-participant Jensen–Shannon distance ({who})",
                "Cell = mean distance over shared design trials; 0 = identical time "
                "allocation.",
                lambda m=m: _figures().heatmap_figure(m, "JS distance", vmin=0,
                                                      fmt="{:.2f}")))
        ps = ps_all[ps_all["row"].isin(people_of[group])]
        if not ps.empty:
            people = sorted(set(ps["row"]))
            m = js_matrix(ps, rows=people)
            with_mean = pd.concat([m, m.mean(axis=0).to_frame("mean over participants").T])
            section.items.append(Table(
                ps_name, f"Jensen–Shannon distance of each participant ({who}) to each "
                "strategy",
                how_js.format(pairs="the participant's trials and the robot trials matched "
                              "to that participant with the same design trial (unmatched "
                              "robot trials: the same design trial); last row = mean over "
                              "participants"),
                ps, _js_display(with_mean), index=True))
            section.items.append(Plot(
                ps_name, f"Participant ({who}) × strategy Jensen–Shannon distance",
                "Cell = a participant's mean distance to a strategy over shared trials.",
                lambda m=m: _figures().heatmap_figure(m, "JS distance", vmin=0,
                                                      fmt="{:.2f}")))
    ss = js_strategy_strategy(dwell)
    if ss.empty:
        notes.append("Fewer than two robot strategies with touches: no strategy × strategy "
                     "distances.")
    else:
        strategies = group_order(sorted(set(ss["row"]) | set(ss["col"])))
        m = js_matrix(ss, rows=strategies, cols=strategies)
        section.items.append(Table(
            "js_strategy_strategy", "Jensen–Shannon distance between strategies",
            how_js.format(pairs="pairs of trials with the same design trial matched to the "
                          "same participant"), ss, _js_display(m), index=True))
        section.items.append(Plot(
            "js_strategy_strategy", "Strategy × strategy Jensen–Shannon distance",
            "Cell = mean distance over shared trials.",
            lambda m=m: _figures().heatmap_figure(m, "JS distance", vmin=0, fmt="{:.3f}")))
    return section


def _most_touched_section(records: Records, comp: pd.DataFrame, tie: str) -> Section:
    section = Section("Most-touched object")
    table = most_touched(comp, records.touches, tie=tie)
    rule = {"fractional": "a trial whose top count is shared by k comparisons earns 1/k when "
                          "the response is one of them",
            "any": "a tie earns full credit when the response is among the tied comparisons",
            "none": "a tied trial earns no credit",
            "exclude": "tied trials are left out"}[tie]
    shown = pd.DataFrame({"Group": _titles(table["group"]), "Trials": table["n_trials"],
                          "Tied": table["n_tied"],
                          "Credit": [fmt_number(v, 2) for v in table["credit"]],
                          "Most touched = chosen": [fmt_percent(v) for v in table["share"]]})
    section.items.append(Table(
        "most_touched", "Most-touched comparison is the chosen one",
        "Most-touched = the comparison (1–4) with the most touch records in the trial; share "
        f"of trials where it is the response. Tie rule '{tie}': {rule}. Trials without touch "
        "records are left out; a trial without a response earns nothing.", table, shown))
    section.items.append(Plot(
        "most_touched", "Most-touched comparison = chosen", "Share per group (tie rule above).",
        lambda: _figures().most_touched_figure(table)))
    return section


def _confusion_section(comp: pd.DataFrame) -> Section:
    section = Section("Confusion over fabrics")
    fabrics = sorted(set(comp["reference"].astype(str)).union(
        *[set(comp[f"comparison_{i}"].astype(str)) for i in range(1, 5)]))
    normalised = {}
    for group in group_order(comp["group"].astype(str).unique().tolist()):
        part = comp[comp["group"] == group]
        counts = confusion_matrix(part, fabrics)
        normalised[group] = confusion_matrix(part, fabrics, normalize=True)
        unanswered = int(part["response"].isna().sum())
        shown = counts.copy()
        shown.index.name = "reference \\ chosen"
        section.items.append(Table(
            f"confusion_{group}", f"Confusion matrix — {group_title(group)}",
            "Rows = reference fabric, columns = fabric on the chosen platform; cells = number "
            "of trials" + (f" ({unanswered} unanswered trials left out)." if unanswered
                           else "."), counts.rename_axis("reference"), shown, index=True))
    section.items.append(Plot(
        "confusion", "Confusion matrices (row-normalised)",
        "Cell = share of the trials with that reference fabric in which the fabric of the "
        "chosen platform was that column's fabric; the diagonal is per-fabric accuracy.",
        lambda: _figures().confusion_figure(normalised)))
    fab = fabric_accuracy(comp)
    shown = fab.map(lambda v: fmt_percent(v, 1))
    shown.columns = _titles(list(fab.columns))
    shown.index.name = "Reference fabric"
    section.items.append(Table(
        "fabric_accuracy", "Accuracy per reference fabric",
        "Share of the group's trials with that reference fabric answered correctly (pooled).",
        fab.rename_axis("reference"), shown, index=True))
    return section


def _learning_section(records: Records, notes: list[str]) -> Section:
    section = Section("Learning curves")
    if records.rounds.empty:
        notes.append("No rounds records: learning curves are left out.")
        return section
    sweep = sweep_set(records.trials)
    curves = learning_curves(records.rounds, sweep)
    if curves.empty:
        notes.append("No rounds records belong to the sweep's robot trials: learning curves "
                     "are left out.")
        return section
    last = int(curves["round"].max())
    shown_rounds = sorted(set(range(0, last + 1, 5)) | {last})
    part = curves[curves["round"].isin(shown_rounds)]
    display = pd.DataFrame({
        "Configuration": part["configuration"], "Strategy": _titles(part["group"]),
        "Round": part["round"], "Agents": part["n_units"], "Trials": part["n_trials"],
        "Accuracy": [_pm(m, s) for m, s in zip(part["accuracy_mean"], part["accuracy_sd"],
                                               strict=True)],
        "Mean variance": [f"{fmt_number(m, 4)} ± {fmt_number(s, 4)}" for m, s in
                          zip(part["variance_mean"], part["variance_sd"], strict=True)],
        "Entropy (nats)": [f"{fmt_number(m, 3)} ± {fmt_number(s, 3)}" for m, s in
                           zip(part["entropy_mean"], part["entropy_sd"], strict=True)]})
    section.items.append(Table(
        "learning_curves", "Learning curves (every 5th round shown; the CSV has all)",
        "Rounds records joined to their trials on (agent, trial). Per run: mean over its trials "
        "of correct, of the mean of var_1..var_4, and of entropy at each round; then mean ± SD "
        "(ddof = 1) across runs. Trials that stopped earlier do not count in later rounds.",
        curves, display))
    for conf in sorted(curves["configuration"].astype(str).unique()):
        part = curves[curves["configuration"] == conf]
        slug = "".join(ch if ch.isalnum() else "-" for ch in conf)
        section.items.append(Plot(
            f"learning_curves_{slug}", f"Learning curves — configuration '{conf}'",
            "Line = mean across runs, shaded band = ± SD across runs.",
            lambda part=part, conf=conf: _figures().learning_figure(part, f"configuration: "
                                                                          f"{conf}")))
    return section


def _classify_section(record: pd.DataFrame) -> Section:
    """The supervised experiment (``tart robot classify``), if its record is in the data."""
    from analysis.classify import classify_curves, final_accuracy

    section = Section("Supervised classification (the paper's Fig. 2)")
    if record.empty:
        return section
    final = final_accuracy(record)
    display = pd.DataFrame({
        "Model": final["model"], "Runs": final["runs"], "Step": final["step"],
        "Training accuracy": [_pm(m, s) for m, s in zip(final["train_mean"], final["train_sd"],
                                                        strict=True)],
        "Validation accuracy": [_pm(m, s) for m, s in zip(final["val_mean"], final["val_sd"],
                                                          strict=True)]})
    section.items.append(Table(
        "classify_final", "Final accuracy of the supervised experiment",
        "tart robot classify: every layer trained, no dropout, on the same training and "
        "validation touches for every model; mean ± SD (ddof = 1) across runs at the last step.",
        final, display))
    curves = classify_curves(record)
    section.items.append(Plot(
        "classify_curves", "Training and validation accuracy per step",
        "Line = mean across runs, shaded band = ± SD across runs.",
        lambda: _figures().classify_figure(curves)))
    return section


def _classify_summary(record: pd.DataFrame) -> str:
    runs = record[["model", "run"]].drop_duplicates()
    return (f"Supervised experiment: {runs['model'].nunique()} model(s), {len(runs)} runs, "
            f"up to step {int(record['step'].max())}.")


def _stats_section(comp: pd.DataFrame, notes: list[str]) -> Section:
    section = Section("Statistics")
    matched = comp[(comp["agent_kind"] == "robot") & comp["matched_to"].notna()]
    humans = comp[is_participant(comp)]
    if humans.empty or matched.empty:
        notes.append("No participant trials with matched robot trials: McNemar and the paired "
                     "per-participant tests are left out.")
    else:
        mc = mcnemar_vs_humans(comp)
        section.items.append(Table(
            "stats_mcnemar", "Participants vs each strategy on the same trials (McNemar)",
            "Each matched robot trial paired with the trial of its participant with the same "
            "design trial; humans and simulated participants are tested apart "
            "('Participants'). Exact p = two-sided binomial test of the discordant pairs against "
            "1/2; χ² with continuity correction (|b − c| − 1)² / (b + c), df = 1.", mc,
            pd.DataFrame({
                "Participants": _titles(mc["versus"]),
                "Strategy": _titles(mc["group"]), "Pairs": mc["n_pairs"],
                "Both correct": mc["both_correct"], "Participant only": mc["human_only"],
                "Robot only": mc["robot_only"], "Both wrong": mc["both_wrong"],
                "Exact p": [fmt_p(p) for p in mc["p_exact"]],
                "χ² (cc)": [fmt_number(v, 3) for v in mc["chi2"]],
                "χ² p": [fmt_p(p) for p in mc["p_chi2"]]})))
        pp = paired_participants(comp)
        section.items.append(Table(
            "stats_paired", "Per-participant accuracy: participants vs each strategy",
            "Each participant's accuracy paired with the strategy's accuracy on the trials "
            "matched to that participant; paired t-test (pingouin.ttest, paired=True) and "
            "Wilcoxon signed-rank test (pingouin.wilcoxon); – when every difference is 0.", pp,
            pd.DataFrame({
                "Participants": _titles(pp["versus"]),
                "Strategy": _titles(pp["group"]), "n": pp["n"],
                "Participant mean": [fmt_percent(v) for v in pp["mean_human"]],
                "Robot": [fmt_percent(v) for v in pp["mean_robot"]],
                "t": [fmt_number(v, 3) for v in pp["T"]],
                "dof": [fmt_number(v, 0) for v in pp["dof"]],
                "t-test p": [fmt_p(p) for p in pp["p_t"]],
                "Cohen's d": [fmt_number(v, 3) for v in pp["cohen_d"]],
                "W": [fmt_number(v, 1) for v in pp["W"]],
                "Wilcoxon p": [fmt_p(p) for p in pp["p_w"]]})))
    cq = cochran_strategies(comp)
    if cq.empty:
        notes.append("Fewer than two robot strategies on shared trials: Cochran's Q is left "
                     "out.")
    else:
        section.items.append(Table(
            "stats_cochran", "Across strategies (Cochran's Q)",
            "Correctness of every strategy on the trials all of them did (same design trial, "
            "matched to the same participant); pingouin.cochran.", cq,
            pd.DataFrame({"Strategies": cq["n_strategies"], "Trials": cq["n_trials"],
                          "Q": [fmt_number(v, 3) for v in cq["Q"]], "dof": cq["dof"],
                          "p": [fmt_p(p) for p in cq["p_val"]]})))
    return section


def _figures():
    from analysis import figures

    return figures


def build_report(
    data_dir: str | Path,
    tie: str = "fractional",
    configuration: str | None = None,
    js_exclude: Sequence[str] = ("yoto",),
    touches: str = "prefer-video",
    simulated: str = "include",
) -> Report:
    """Read the records under ``data_dir`` and compute every table (figures are drawn later).

    Parameters
    ----------
    data_dir : path
        Folder searched (recursively) for record TSVs.
    tie : str
        Tie rule of the most-touched object (see :func:`analysis.most_touched`).
    configuration : str, optional
        Robot configuration of the comparison set (default: the most common among
        matched robot trials).
    js_exclude : sequence of str
        Strategies left out of the Jensen–Shannon comparison (YOTO does not explore).
    touches : {"prefer-video", "video", "live"}
        The one touch source per trial of every touch-based number
        (:func:`analysis.sources.select_touch_source`).
    simulated : {"include", "exclude", "only"}
        Simulated participants beside the humans, left out, or alone.
    """
    from analysis.classify import read_classify

    classify = read_classify(data_dir) if Path(data_dir).is_dir() else pd.DataFrame()
    if not classify.empty and not find_records(Path(data_dir))["trials"]:
        # a folder with only the supervised experiment
        return Report(str(data_dir), [_classify_section(classify)], [
            "No trials records (*_beh.tsv): only the supervised experiment "
            "(tart robot classify) is reported."], [_classify_summary(classify)])
    records = load_records(data_dir, touches=touches, simulated=simulated)
    notes = list(records.notes)
    comp, conf = comparison_set(records.trials, configuration)
    kinds = set(comp["agent_kind"].astype(str))
    if "simulated" in kinds:
        n_sim = comp.loc[comp["agent_kind"] == "simulated", "unit"].nunique()
        notes.insert(0, f"{n_sim} of the participants are SIMULATED (agent_kind = simulated, "
                        "made by tart simulate participants from a behavioural model, not "
                        "people): they are shown apart as 'Simulated participants' in every "
                        "table and figure and never pooled with humans. Leave them out with "
                        "tart analyze --simulated exclude.")
    if "human" not in kinds and "simulated" not in kinds:
        notes.append("No participant trials: the participants' columns, per-participant and "
                     "touches-per-design-trial tables, participant–robot distances and tests "
                     "are left out.")
    elif "human" not in kinds:
        notes.append("No human trials: the Humans column is left out (the comparison is with "
                     "simulated participants only).")
    if "robot" not in kinds:
        notes.append("No robot trials: strategy columns, Table I, learning curves and the "
                     "strategy tests are left out.")
    sections = [_accuracy_section(records, comp, conf, notes),
                _touches_section(records, comp, notes)]
    if records.touches.empty:
        notes.append("No touch records: dwell distributions, Jensen–Shannon distances and the "
                     "most-touched object are left out.")
    else:
        sections.append(_dwell_section(records, comp, js_exclude, notes))
        sections.append(_most_touched_section(records, comp, tie))
    sections.append(_confusion_section(comp))
    from analysis.forces import force_display, force_distribution  # press forces (hardware)

    forces = force_distribution(records.touches)
    if len(forces):
        sections.append(Section("Press forces", [Table(
            "press_forces", "Press force and depth per robot run (hardware arm)",
            "Robot touches with a recorded force: force at capture, peak force during the press, "
            "depth below the calibrated contact and peak / threshold; median, 95th percentile "
            "(linear) and max per run.", forces, force_display(forces))]))
    if "robot" in set(records.trials["agent_kind"].astype(str)):
        sections.append(_learning_section(records, notes))
    sections.append(_classify_section(classify))
    sections.append(_stats_section(comp, notes))
    n_h = int((records.trials["agent_kind"] == "human").sum())
    n_s = int((records.trials["agent_kind"] == "simulated").sum())
    summary = [
        f"{len(records.trials)} trials ({n_h} human, "
        + (f"{n_s} simulated-participant, " if n_s else "")
        + f"{len(records.trials) - n_h - n_s} robot), "
        f"{len(records.touches)} touches, {len(records.rounds)} rounds, from "
        f"{sum(len(v) for v in records.files.values())} record files.",
        f"Participants: {comp.loc[comp['agent_kind'] == 'human', 'unit'].nunique()} human"
        + (f", {comp.loc[comp['agent_kind'] == 'simulated', 'unit'].nunique()} simulated"
           if n_s else "") + "; "
        f"strategies: {', '.join(_titles(group_order([g for g in comp['group'].astype(str).unique() if g not in PARTICIPANT_GROUPS]))) or 'none'}"  # noqa: E501
        + (f" (comparison configuration '{conf}')." if conf else "."),
    ]
    return Report(str(data_dir), [s for s in sections if s.items], notes, summary)


# --- writing ------------------------------------------------------------------------------

TEMPLATE = "report.html.j2"
"""The report's Jinja2 template, a file of the ``analysis`` package."""


def _template() -> str:
    from importlib.resources import files

    return files("analysis").joinpath(TEMPLATE).read_text(encoding="utf-8")


def _cells(table: Table) -> tuple[list[str], list[list[str]]]:
    frame = table.display
    header = [str(c) for c in frame.columns]
    rows = [[str(v) for v in row] for row in frame.itertuples(index=False, name=None)]
    if table.index:
        header = [str(frame.index.name or ""), *header]
        rows = [[str(i), *r] for i, r in zip(frame.index, rows, strict=True)]
    return header, rows


def _write(path: Path, text: str) -> None:
    path.write_text(text, encoding="utf-8", newline="\n")


def write_report(report: Report, out: str | Path, figures: bool = True) -> Path:
    """Write the report's files under ``out`` (replacing an earlier report there).

    Returns the path of ``report.html``. Refuses to replace a folder that is not
    empty and holds no ``report.html`` (it is not an earlier report).
    """
    import jinja2

    out = Path(out)
    if out.exists() and (not out.is_dir() or (any(out.iterdir())
                                              and not (out / "report.html").is_file())):
        raise TartError(f"{out}: exists and is not an earlier report (no report.html); "
                        "choose another --out")
    with staged_directory(out) as tmp:
        (tmp / "tables").mkdir()
        if figures:
            (tmp / "figures").mkdir()
        sections = []
        for section in report.sections:
            items = []
            for item in section.items:
                if isinstance(item, Table):
                    _write(tmp / "tables" / f"{item.name}.csv",
                           to_csv(item.data, index=item.index and not isinstance(
                               item.data.index, pd.RangeIndex)))
                    _write(tmp / "tables" / f"{item.name}.md",
                           f"**{item.title}**\n\n{to_markdown(item.display, item.index)}\n"
                           f"{item.how}\n")
                    _write(tmp / "tables" / f"{item.name}.tex",
                           to_latex(item.display, item.index, caption=item.title))
                    header, rows = _cells(item)
                    items.append({"kind": "table", "name": item.name, "title": item.title,
                                  "how": item.how, "header": header, "rows": rows})
                elif figures:
                    from analysis.figures import save_figure

                    fig = item.draw()
                    width = round(fig.get_size_inches()[0] * 110)
                    save_figure(fig, tmp / "figures" / item.name)
                    items.append({"kind": "figure", "name": item.name, "title": item.title,
                                  "how": item.how, "width": width})
            anchor = "".join(ch if ch.isalnum() else "-" for ch in section.title.lower())
            sections.append({"title": section.title, "anchor": anchor, "entries": items})
        notes = list(report.notes)
        if not figures:
            notes.append("Figures were not drawn (--no-figures).")
        html = jinja2.Environment(autoescape=True).from_string(_template()).render(
            data_dir=report.data_dir, version=__version__, summary=report.summary,
            notes=notes, sections=sections)
        _write(tmp / "report.html", html)
    return out / "report.html"


def analyze(data_dir: str | Path, out: str | Path, figures: bool = True,
            tie: str = "fractional", configuration: str | None = None,
            js_exclude: Sequence[str] = ("yoto",), touches: str = "prefer-video",
            simulated: str = "include") -> Path:
    """Analyse the records under ``data_dir`` and write the report to ``out``.

    Parameters
    ----------
    data_dir : path
        Folder searched (recursively) for record TSVs.
    out : path
        Report folder (replaced if it holds an earlier report).
    figures : bool
        Draw the figures (PNG and PDF).
    tie, configuration, js_exclude, touches, simulated
        As in :func:`build_report`.

    Returns the path of ``report.html``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from analysis.synthetic import write_synthetic_records
    >>> root = pathlib.Path(tempfile.mkdtemp())
    >>> _ = write_synthetic_records(root / "data", participants=2, seeds=0)
    >>> analyze(root / "data", root / "report", figures=False).name
    'report.html'
    """
    report = build_report(data_dir, tie=tie, configuration=configuration, js_exclude=js_exclude,
                          touches=touches, simulated=simulated)
    return write_report(report, out, figures=figures)

