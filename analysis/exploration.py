"""How each participant explores: the exploration model's fit, as the report shows it.

``tart fit exploration DATA`` fits the exploration model of ``study/simulate.py`` to every
participant and writes a fit file (``*_exploration.tsv``, schema
:data:`protocols.exploration.EXPLORATION`) and a model comparison beside it
(``*_explorationmodels.tsv``); by default under ``DATA/derivatives/exploration/``. The
analysis reads them (it does not fit: the fit is the study wing's) and reduces them:
each participant's parameters with their intervals, which next-visit model predicts their
held-out visits best, and, over participants as units, whether the full model predicts
better than each simpler one (Wilcoxon signed-rank and paired t on the per-participant
held-out log-likelihoods per touch; humans and simulated participants apart).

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

from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import ttest_rel, wilcoxon

from protocols import read_table
from protocols.exploration import (
    EXPLORATION,
    EXPLORATION_MODELS,
    EXPLORATION_SUFFIX,
    MODELS,
    PARAMETERS,
    models_path,
)

__all__ = ["DISPLAYED", "model_tests", "models_wide", "parameters_wide", "read_exploration"]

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
