"""How each participant explores: the exploration model's fit (``tart fit exploration``)."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pandas as pd

from analysis.exploration import (
    DISPLAYED,
    model_tests,
    models_wide,
    parameters_wide,
    read_exploration,
)
from analysis.groups import PARTICIPANT_KINDS, group_title
from analysis.report.items import Context, Plot, Table, figures, section
from analysis.report.tables import fmt_number, fmt_p

_HEADERS = {"right_to_left": "Right to left", "revisit_reference": "r (reference)",
            "revisit_chosen": "s (chosen)", "preference_1": "w1", "preference_2": "w2",
            "preference_3": "w3", "preference_4": "w4", "touches_mean": "Touches m",
            "touches_slope": "Slope b", "touches_noise_sd": "Noise σ"}
_MODEL_HEADERS = {"uniform": "Uniform", "position": "Position only",
                  "leader": "Revisit the leader", "full": "Full model"}


def _cell(row: pd.Series, name: str) -> str:
    estimate = row[name]
    if not np.isfinite(estimate):
        return "n/a"
    digits = 1 if name.startswith("touches") else 2
    text = (f"{fmt_number(estimate, digits)} [{fmt_number(row[name + '_low'], digits)}, "
            f"{fmt_number(row[name + '_high'], digits)}]")
    return text if row[name + "_identified"] else text + " †"


@section(45, "How each participant explores")
def exploration_section(ctx: Context) -> Iterator[Table | Plot]:
    """Each participant's fitted exploration model, and which next-visit model explains them."""
    records = ctx.records
    kinds = [k for k in PARTICIPANT_KINDS
             if (records.trials["agent_kind"] == k).any()]
    if not kinds or ctx.data_dir is None:
        return
    parameters, models = read_exploration(ctx.data_dir)
    if parameters.empty:
        if len(records.touches):
            ctx.notes.append("No exploration fit under the data folder: `tart fit exploration "
                             "DATA` fits each participant's way of exploring (the model of "
                             "tart simulate participants) and this report then shows it.")
        return
    present = set(records.trials.loc[records.trials["agent_kind"].isin(kinds), "agent"]
                  .astype(str))
    parameters = parameters[parameters["agent"].astype(str).isin(present)]
    models = models[models["agent"].astype(str).isin(present)]
    wide = parameters_wide(parameters)
    if wide.empty:
        return
    scores = models_wide(models)
    files = sorted(set(read_exploration(ctx.data_dir)[0]["file"]))
    for kind in kinds:
        own = wide[wide["agent_kind"] == kind].reset_index(drop=True)
        if own.empty:
            continue
        who = group_title(PARTICIPANT_KINDS[kind]).lower()
        suffix = "" if kind == "human" else "_simulated"
        shown = pd.DataFrame({"Participant": own["agent"], "Trials": own["n_trials"],
                              "Later visits": own["n_later"],
                              **{_HEADERS[n]: [_cell(r, n) for _, r in own.iterrows()]
                                 for n in DISPLAYED}})
        yield Table(
            f"exploration_parameters{suffix}", f"Exploration model per participant ({who})",
            "Maximum-likelihood estimates [95 % profile-likelihood interval] of the model "
            "of tart simulate participants, fitted to each participant's touches (one "
            "source per trial, video when present) by tart fit exploration: the share of "
            "right-to-left first sweeps; r, the probability that a later visit goes back to "
            "the reference; s, that one not to the reference goes to the comparison finally "
            "chosen; w1–w4, the positional preference among the other comparisons; touches "
            "per trial m + b·z (z: the layout's standardised difficulty, needs a similarity "
            "matrix; n/a without one) with noise σ, rounded and clipped to 5–9. † = the "
            "interval spans the parameter's whole range: these records do not pin it down. "
            f"Fit file(s): {', '.join(files)}.", own, shown)
        scored = scores[scores["agent_kind"] == kind] if len(scores) else scores
        if len(scored):
            cols = [m for m in _MODEL_HEADERS if m in scored]
            yield Table(
                f"exploration_models{suffix}",
                f"Which next-visit model explains each participant ({who})",
                "Held-out log-likelihood per later visit (nats; leave one trial out: each "
                "trial's visits scored by the model fitted to the participant's other "
                "trials, add-one priors). Uniform: any object but the last (ln ¼ = −1.386); "
                "position only: a fixed preference over the five places; revisit the "
                "leader: the reference with r, the chosen comparison with s, the others "
                "alike; full: the model (r, s and the positional preference). Higher is "
                "better; Best = the highest.", scored,
                pd.DataFrame({"Participant": scored["agent"],
                              "Visits scored": scored["n_touches"],
                              **{_MODEL_HEADERS[m]: [fmt_number(v, 3) for v in scored[m]]
                                 for m in cols},
                              "Best": [_MODEL_HEADERS.get(b, "n/a") if isinstance(b, str)
                                       else "n/a" for b in scored["best"]]}))
            tests = model_tests(models[models["agent_kind"] == kind])
            if len(tests):
                yield Table(
                    f"exploration_model_tests{suffix}",
                    f"The full model against each simpler one ({who})",
                    "Over participants as units: the mean (SD) of each participant's "
                    "held-out log-likelihood per visit under the full model minus under the "
                    "simpler one, how many participants the full model predicts better, the "
                    "exact Wilcoxon signed-rank test and the paired t-test (two-sided).",
                    tests, pd.DataFrame({
                        "Simpler model": [_MODEL_HEADERS[m] for m in tests["model"]],
                        "Participants": tests["participants"],
                        "Difference (nats/visit)": [
                            f"{fmt_number(d, 3)} ({fmt_number(s, 3)})"
                            for d, s in zip(tests["difference"], tests["sd"], strict=True)],
                        "Full model better": tests["better"],
                        "Wilcoxon p": [fmt_p(p) for p in tests["wilcoxon_p"]],
                        "Paired t p": [fmt_p(p) for p in tests["t_p"]]}))
        own_scores = scored if len(scored) else None
        yield Plot(
            f"exploration{suffix}", f"How each participant explores ({who})",
            "Left: r and s with their 95 % intervals; middle: the positional preference; "
            "right: each next-visit model's held-out log-likelihood per visit (dotted: the "
            "uniform model's ln ¼).",
            lambda own=own, own_scores=own_scores: figures().exploration_figure(own,
                                                                                 own_scores),
            weight=1.5)
    others = wide[wide["other_opening"] > 0]
    if len(others):
        ctx.notes.append(
            f"{len(others)} participant(s) opened some trials with no sweep of the "
            "comparisons (the share other_opening in the fit file); the model's first-visit "
            "rule does not describe those trials, whose later visits are still fitted.")
