"""How each participant explores: the exploration model's fit (``tart fit exploration``).

``tart fit exploration DATA`` fits the exploration model of ``study/simulate.py`` to every
participant and writes a fit file (``*_exploration.tsv``, schema
:data:`protocols.exploration.EXPLORATION`) and a model comparison beside it
(``*_explorationmodels.tsv``); by default under ``DATA/derivatives/exploration/``. The
analysis reads them (it does not fit: the fit is the study wing's) and reduces them:
each participant's parameters with their intervals, which next-visit model predicts their
held-out visits best, and, over participants as units, whether the full model predicts
better than each simpler one (Wilcoxon signed-rank and paired t on the per-participant
held-out log-likelihoods per touch; humans and simulated participants apart). The
reductions are plain functions of tidy frames, usable apart from the report; the section
(:func:`exploration_section`) shows them.

Examples
--------
>>> import pandas as pd
>>> m = pd.DataFrame({"agent": ["a", "a", "b", "b"], "agent_kind": ["human"] * 4,
...                   "model": ["uniform", "full"] * 2, "loglik_per_touch": [-1.39, -1.1,
...                   -1.39, -1.2], "n_touches": [50] * 4, "best": [0, 1, 0, 1]})
>>> model_tests(m)[["model", "participants", "difference"]].values.tolist()
[['uniform', 2, 0.24]]
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import ttest_rel, wilcoxon

from analysis.groups import PARTICIPANT_KINDS, group_title
from analysis.report.items import Context, Plot, Table, figures, section
from analysis.report.tables import fmt_number, fmt_p
from protocols import read_table
from protocols.exploration import (
    EXPLORATION,
    EXPLORATION_MODELS,
    EXPLORATION_SUFFIX,
    MODELS,
    PARAMETERS,
    models_path,
)

__all__ = ["DISPLAYED", "exploration_section", "model_tests", "models_wide", "parameters_wide",
           "read_exploration"]

DISPLAYED = ("right_to_left", "revisit_reference", "revisit_chosen", "preference_1",
             "preference_2", "preference_3", "preference_4", "touches_mean", "touches_slope",
             "touches_noise_sd")
"""The parameters the report's table shows (``other_opening`` is said in a note when > 0)."""


def read_exploration(data_dir: str | Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Every fit file under ``data_dir`` and its model comparison (empty frames if none).

    A participant fitted in two files keeps the rows of the last one in path order (a
    later fit supersedes an earlier one); a malformed file stops the report with the
    reader's one-line error (file, row, column).

    Returns
    -------
    (parameters, models)
        The files' rows (:data:`~protocols.exploration.EXPLORATION`,
        :data:`~protocols.exploration.EXPLORATION_MODELS` columns) and a ``file`` column.
    """
    root = Path(data_dir)
    files = sorted(root.rglob(f"*{EXPLORATION_SUFFIX}")) if root.is_dir() else []
    parameters, models = [], []
    for path in files:
        parameters.append(read_table(path, EXPLORATION).assign(file=str(path)))
        other = models_path(path)
        if other.is_file():
            models.append(read_table(other, EXPLORATION_MODELS).assign(file=str(path)))
    if not parameters:
        return (pd.DataFrame(columns=[*EXPLORATION.column_names, "file"]),
                pd.DataFrame(columns=[*EXPLORATION_MODELS.column_names, "file"]))
    p = pd.concat(parameters, ignore_index=True)
    last = p.groupby("agent")["file"].transform("max")
    p = p[p["file"] == last].reset_index(drop=True)
    m = (pd.concat(models, ignore_index=True) if models
         else pd.DataFrame(columns=[*EXPLORATION_MODELS.column_names, "file"]))
    if len(m):
        chosen = p.groupby("agent")["file"].first()
        m = m[m["file"].to_numpy(object) == chosen.reindex(m["agent"]).to_numpy(object)]
    return p, m.reset_index(drop=True)


def parameters_wide(parameters: pd.DataFrame) -> pd.DataFrame:
    """One row per participant: ``<parameter>``, ``<parameter>_low``, ``<parameter>_high``.

    Also ``agent_kind``, ``n_trials`` (trials with visits) and ``n_later`` (later visits).
    """
    if parameters.empty:
        return pd.DataFrame()
    rows = []
    for agent, cell in parameters.groupby("agent", sort=True):
        by = cell.set_index("parameter")
        row = {"agent": agent, "agent_kind": str(cell["agent_kind"].iloc[0]),
               "n_trials": int(by.loc["other_opening", "n_trials"])
               if "other_opening" in by.index else 0,
               "n_later": int(by.loc["revisit_reference", "n_events"])
               if "revisit_reference" in by.index else 0}
        for name in PARAMETERS:
            for suffix, column in (("", "estimate"), ("_low", "ci_low"), ("_high", "ci_high")):
                row[name + suffix] = float(by.loc[name, column]) if name in by.index \
                    and pd.notna(by.loc[name, column]) else np.nan
            row[name + "_identified"] = int(by.loc[name, "identified"]) \
                if name in by.index else 0
        rows.append(row)
    return pd.DataFrame(rows)


def models_wide(models: pd.DataFrame) -> pd.DataFrame:
    """One row per participant: each model's held-out log-likelihood per touch and the best."""
    if models.empty:
        return pd.DataFrame()
    wide = models.pivot(index="agent", columns="model", values="loglik_per_touch")
    wide = wide.reindex(columns=[m for m in MODELS if m in wide.columns])
    best = models[models["best"] == 1].set_index("agent")["model"]
    touches = models.groupby("agent")["n_touches"].max()
    kinds = models.groupby("agent")["agent_kind"].first()
    out = wide.reset_index()
    out.insert(1, "agent_kind", kinds.reindex(out["agent"]).to_numpy())
    out.insert(2, "n_touches", touches.reindex(out["agent"]).to_numpy())
    out["best"] = best.reindex(out["agent"]).to_numpy()
    out.columns.name = None
    return out


def model_tests(models: pd.DataFrame, against: str = "full") -> pd.DataFrame:
    """Does ``against`` predict held-out visits better than each simpler model?

    Over participants as units (each participant's held-out log-likelihood per touch is one
    value; humans and simulated participants apart): the mean difference ``against −
    model`` (nats per touch), the participants whose ``against`` is higher, the exact
    Wilcoxon signed-rank p (two-sided; the normal approximation above 50 participants) and
    the paired t-test p.

    Returns
    -------
    pandas.DataFrame
        One row per kind of participant and simpler model: ``agent_kind``, ``model``,
        ``participants``, ``difference``, ``sd``, ``better`` (participants), ``wilcoxon_p``,
        ``t_p``.
    """
    rows = []
    if models.empty:
        return pd.DataFrame(columns=["agent_kind", "model", "participants", "difference",
                                     "sd", "better", "wilcoxon_p", "t_p"])
    scored = models[models["loglik_per_touch"].notna()]
    for kind, cell in scored.groupby("agent_kind", sort=True):
        wide = cell.pivot(index="agent", columns="model", values="loglik_per_touch")
        if against not in wide:
            continue
        for model in [m for m in MODELS if m != against and m in wide]:
            pair = wide[[against, model]].dropna()
            d = (pair[against] - pair[model]).to_numpy(float)
            n = len(d)
            wp = tp = np.nan
            if n >= 2 and np.any(d != 0):
                wp = float(wilcoxon(d, method="exact" if n <= 50 else "approx").pvalue)
                tp = float(ttest_rel(pair[against], pair[model]).pvalue) if np.std(d) > 0 \
                    else 0.0
            rows.append({"agent_kind": kind, "model": model, "participants": n,
                         "difference": round(float(d.mean()), 12) if n else np.nan,
                         "sd": float(d.std(ddof=1)) if n > 1 else np.nan,
                         "better": int((d > 0).sum()), "wilcoxon_p": wp, "t_p": tp})
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- the section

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
