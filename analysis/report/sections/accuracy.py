"""Accuracy: Table II (participants and strategies), Table I (configurations), per participant."""

from __future__ import annotations

from collections.abc import Iterator

import pandas as pd

from analysis.accuracy import accuracy, participant_accuracy
from analysis.load import sweep_set
from analysis.report.items import Context, Plot, Table, figures, mean_sd, section, titles
from analysis.report.tables import fmt_number, fmt_p, fmt_percent


def pooled_trial_sd(n_correct: pd.Series, n_trials: pd.Series) -> pd.Series:
    """SD (ddof = 1) of the 0/1 outcomes of the pooled trials, as the paper's Table I ± reads.

    Examples
    --------
    >>> float(pooled_trial_sd(pd.Series([16]), pd.Series([32])).round(4).iloc[0])
    0.508
    """
    n = n_trials.astype("float64")
    p = n_correct.astype("float64") / n
    return (p * (1 - p) * n / (n - 1)).where(n > 1) ** 0.5


def table1_cell(row) -> str:
    """A Table I cell: pooled share ± SD over trials, then mean ± SD over runs, labelled."""
    runs = "n/a" if pd.isna(row.sd) else fmt_percent(row.sd)
    return (f"{mean_sd(row.pooled, row.sd_trials)} (SD over {row.n_trials} trials); "
            f"{fmt_percent(row.mean)} ± {runs} (SD over {row.n_units} "
            f"run{'s' if row.n_units != 1 else ''})")


def _interval(low: pd.Series, high: pd.Series) -> list[str]:
    return ["n/a" if pd.isna(a) else f"{fmt_percent(a)} – {fmt_percent(b)}"
            for a, b in zip(low, high, strict=True)]


@section(10, "Accuracy")
def accuracy_section(ctx: Context) -> Iterator[Table | Plot]:
    """Table II and its figure, Table I (the sweep), every group in full, every participant."""
    records, conf = ctx.records, ctx.configuration
    acc = accuracy(ctx.comparison, order=ctx.order)
    where = f"robot trials of configuration '{conf}'" if conf else "no robot trials"
    table2 = pd.DataFrame(
        [[mean_sd(m, s) for m, s in zip(acc["mean"], acc["sd"], strict=True)],
         _interval(acc["t_low"], acc["t_high"]),
         [fmt_p(p) for p in acc["p_val"]],
         [f"{u} / {n}" for u, n in zip(acc["n_units"], acc["n_trials"], strict=True)]],
        columns=titles(acc["group"]),
        index=["Accuracy (mean ± SD)", "95 % CI over agents (t)", "Binomial p vs 0.25",
               "Agents / trials"])
    yield Table(
        "table2_accuracy", "Table II — accuracy of participants and robot strategies",
        "Mean over agents of each agent's share of correct trials ± SD across agents "
        "(ddof = 1; a robot run matched to a participant counts as one agent per participant); "
        "the 95 % interval is over agents, the independent units: mean ± t(agents − 1) · "
        "SD / √agents (clipped to 0–100 %; n/a for one agent), so it says where the mean "
        "of people (or runs) like these lies, not only these trials. The exact two-sided "
        "binomial test against 0.25 pools the group's trials, which is exact under its "
        "null (every agent guessing: then trials are independent); it says the group is "
        "not guessing, not by how much. Participants: every trial of a human (Humans) or of a "
        "simulated participant (Simulated participants, model-made, never pooled with "
        f"humans); robots: the {where}"
        + (", matched trials only when there are any." if conf else ".")
        + " Robot agents and trials count independent trajectories: a robot trial that "
        "replays one already counted (same seeds, layout and strategy) is counted once.",
        acc, table2, index=True)
    yield Plot(
        "accuracy", "Accuracy per group",
        "Bar = mean over agents; whisker = 95 % t interval over agents (none for one "
        "agent); dashed = chance.",
        lambda: figures().accuracy_figure(acc, colours=ctx.colours))

    sweep = sweep_set(records.trials)
    if sweep.empty:
        ctx.notes.append("No robot trials: Table I (configurations × strategies) is left out.")
    else:
        acc1 = accuracy(sweep, group=["configuration", "group"], order=ctx.order)
        acc1["sd_trials"] = pooled_trial_sd(acc1["n_correct"], acc1["n_trials"])
        strategies = ctx.groups(acc1["group"])
        confs = sorted(acc1["configuration"].astype(str).unique())
        cells = {(c, g): table1_cell(row) for c, g, row in zip(
            acc1["configuration"].astype(str), acc1["group"].astype(str),
            acc1.itertuples(index=False), strict=True)}
        table1 = pd.DataFrame([[cells.get((c, g), "–") for g in strategies] for c in confs],
                              index=confs, columns=titles(strategies))
        table1.index.name = "Configuration"
        which = ("robot trials not matched to a participant" if
                 sweep["matched_to"].isna().all() else "all robot trials (all are matched)")
        yield Table(
            "table1_configurations", "Table I — accuracy per configuration and strategy",
            "First line, as the paper's Table I prints it: the share of correct trials over "
            "the pooled single trials ± the SD over those trials (ddof = 1, sqrt(p(1 − p) "
            "n / (n − 1))). Second line: the mean ± SD across agents (robot runs, e.g. a "
            "sweep's repetitions) of each run's share of correct trials (SD n/a for one run). "
            f"Over the {which}, grouped by the configuration named in each run's trials "
            "sidecar ('default' when it names none); the CSV's sd_trials is the first SD, sd "
            "the second.", acc1, table1, index=True)

    yield Table(
        "accuracy_groups", "Accuracy per group, in full",
        "As Table II, with the counts, the pooled share (correct / trials) and, for "
        "reading, the Wilson and exact Clopper–Pearson intervals of the pooled trials, "
        "which treat every trial as an independent agent (too narrow when agents "
        "differ).", acc.copy(), pd.DataFrame({
            "Group": titles(acc["group"]), "Agents": acc["n_units"],
            "Trials": acc["n_trials"], "Correct": acc["n_correct"],
            "Mean ± SD": [mean_sd(m, s) for m, s in zip(acc["mean"], acc["sd"], strict=True)],
            "95 % CI over agents (t)": _interval(acc["t_low"], acc["t_high"]),
            "Pooled": [fmt_percent(v) for v in acc["pooled"]],
            "Wilson 95 % CI (pooled)": _interval(acc["ci_low"], acc["ci_high"]),
            "Clopper–Pearson 95 % CI (pooled)": _interval(acc["cp_low"], acc["cp_high"]),
            "Binomial p": [fmt_p(p) for p in acc["p_val"]]}))

    parts = participant_accuracy(records.trials)
    if parts.empty:
        ctx.notes.append("No participant trials: the per-participant table is left out.")
        return
    yield Table(
        "accuracy_participants", "Accuracy per participant",
        "Share of the participant's trials answered correctly, Wilson 95 % CI, exact "
        "binomial test against 0.25, and the mean touches per trial. Kind: a person "
        "(human) or a simulated participant (tart simulate participants).", parts,
        pd.DataFrame({
            "Participant": parts["participant"], "Kind": parts["kind"],
            "Trials": parts["n_trials"], "Correct": parts["n_correct"],
            "Accuracy": [fmt_percent(v) for v in parts["accuracy"]],
            "Wilson 95 % CI": _interval(parts["ci_low"], parts["ci_high"]),
            "Binomial p": [fmt_p(p) for p in parts["p_val"]],
            "Touches / trial": [fmt_number(v, 2) for v in parts["mean_touches"]]}))
