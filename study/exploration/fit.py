"""The exploration model fitted to each participant: ``tart fit exploration DATA``.

For every participant (human or simulated) of a data folder, from their trials and
touches (one touch source per trial, video when present: :mod:`study.exploration.sequences`):

- the model's parameters (:data:`protocols.exploration.PARAMETERS`) by maximum likelihood,
  each with its 95 % profile-likelihood interval and whether the records pin it down
  (:mod:`study.exploration.likelihood`);
- the next-visit models compared by leave-one-trial-out log-likelihood per touch
  (:mod:`study.exploration.models`).

Identifiability, as the model is built:

- ``right_to_left`` is a habit: the simulator draws one direction per participant, so a
  simulated participant's share is 0 or 1 (a person's may lie between);
- ``revisit_reference`` is informed only by departures from a comparison (after the
  reference, the rule redraws a proposal of the reference, so ``P(next | 0)`` does not
  involve it), and ``revisit_chosen`` mostly by departures from the reference;
- the preference ``w`` enters only through its ratios among the comparisons *not* chosen,
  so each ``w_j`` is informed by the trials whose answer was elsewhere; a participant who
  always answers the same place leaves that place's ``w`` unidentified;
- ``touches_slope`` needs the layouts' difficulty, which needs a fabric-similarity matrix
  (``--similarity``); without one every layout is alike and it is ``n/a``; with all
  counts at 5 (or at 9) the count part has no interior and its intervals reach the
  search range (``identified = 0``).

Parameter recovery (``benchmarks/bench_exploration.py``) checks the intervals' coverage
over simulated participants of known parameters.

Examples
--------
>>> import tempfile, pathlib
>>> from study.design_files import write_study_design
>>> from study.simulate import simulate_participants
>>> root = pathlib.Path(tempfile.mkdtemp())
>>> _ = write_study_design(["A", "B", "C", "D", "E"], 2, 1, root / "design")
>>> _ = simulate_participants(root / "design", 2, 7, root / "data")
>>> parameters, models = fit_folder(root / "data")
>>> sorted(set(parameters["agent"])), len(models)
(['sim01', 'sim02'], 8)
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from protocols import DesignError, TartError, write_table
from protocols.dataset import ensure_derivative
from protocols.exploration import (
    EXPLORATION,
    EXPLORATION_MODELS,
    MODELS,
    PARAMETERS,
    models_path,
)
from protocols.records import N_COMPARISONS, OBJECTS
from study.exploration.likelihood import CountLikelihood, OpeningLikelihood, RevisitLikelihood
from study.exploration.models import N_PARAMETERS, held_out_scores
from study.exploration.sequences import read_participant_records, trial_visits

__all__ = ["fit_folder", "fit_participant", "fit_visits", "later_visit_counts",
           "write_fit"]

_IGNORED = (("the exploration model's fits and their next-visit model comparison (tart fit "
             "exploration): BIDS has no suffix for them",
             ("*_exploration.tsv", "*_exploration.json", "*_explorationmodels.tsv",
              "*_explorationmodels.json")),)

_README = """# TART exploration fits

Each participant's way of exploring (tart fit exploration): the exploration model of tart
simulate participants fitted to the touches of the participants in `../../`, as a BIDS
derivative dataset.

- `*_exploration.tsv`: one row per participant and parameter: the maximum-likelihood
  estimate, its 95 % profile-likelihood interval, whether the records identify it, and
  the trials and events it was fitted from.
- `*_explorationmodels.tsv`: one row per participant and next-visit model: the held-out
  (leave-one-trial-out) log-likelihood per visit, and which model is best.
- Each sidecar describes the columns and holds the fit's provenance. `.bidsignore` lists
  these files, as BIDS has no suffix for them.
"""


def later_visit_counts(visits: tuple[int, ...], later: int, chosen: int) -> np.ndarray:
    """The later visits of one trial as counts ``[4, 5, 5]`` (``[chosen - 1, last, next]``).

    >>> float(later_visit_counts((0, 1, 2, 3, 4, 2, 0), 5, chosen=2)[1, 4, 2])
    1.0
    """
    counts = np.zeros((N_COMPARISONS, len(OBJECTS), len(OBJECTS)))
    if later < 1:
        return counts
    for last, nxt in zip(visits[later - 1:-1], visits[later:], strict=True):
        counts[int(chosen) - 1, int(last), int(nxt)] += 1
    return counts


def _chosen(value: Any) -> int | None:
    if value is None or (isinstance(value, float) and np.isnan(value)) or value is pd.NA:
        return None
    return int(value)


def fit_participant(rows: pd.DataFrame, difficulty: np.ndarray | None = None,
                    intervals: bool = True, compare: bool = True
                    ) -> tuple[list[dict], list[dict]]:
    """One participant's parameter rows and model-comparison rows.

    Parameters
    ----------
    rows : pandas.DataFrame
        The participant's trials with visits (:func:`~study.exploration.sequences.trial_visits`).
    difficulty : numpy.ndarray, optional
        Each row's standardised layout difficulty (none: the slope is not estimable).
    intervals : bool
        Compute the profile intervals (the slow part).
    compare : bool
        Score the next-visit models (leave-one-trial-out).

    Returns
    -------
    (list of dict, list of dict)
        Rows of :data:`~protocols.exploration.EXPLORATION` and
        :data:`~protocols.exploration.EXPLORATION_MODELS`.
    """
    agent = str(rows["agent"].iloc[0])
    kind = str(rows["agent_kind"].iloc[0])
    openings = rows["opening"].astype(str)
    sweeps = int(openings.isin(("left_to_right", "right_to_left")).sum())
    opening = OpeningLikelihood(int((openings == "right_to_left").sum()), sweeps,
                                int((openings == "other").sum()), len(rows))
    per_trial = []
    for row in rows.itertuples(index=False):
        chosen = _chosen(row.response)
        per_trial.append(None if chosen is None
                         else later_visit_counts(tuple(row.visits), int(row.later), chosen))
    usable = [t for t in per_trial if t is not None]
    revisits = RevisitLikelihood(np.sum(usable, axis=0) if usable
                                 else np.zeros((N_COMPARISONS, len(OBJECTS), len(OBJECTS))))
    z = np.zeros(len(rows)) if difficulty is None else np.asarray(difficulty, dtype=float)
    counts = CountLikelihood(rows["n_recorded"].astype(int).to_numpy(), z)

    fitted = {**opening.fit(), **revisits.fit(intervals), **counts.fit(intervals)}
    revisit_trials = sum(1 for t in usable if t.sum() > 0)
    evidence = {"right_to_left": (sweeps, sweeps), "other_opening": (len(rows), len(rows))}
    for name in PARAMETERS:
        if name.startswith(("revisit", "preference")):
            evidence[name] = (revisit_trials, revisits.n_visits)
        elif name.startswith("touches"):
            n = len(rows) if (name != "touches_slope" or counts.has_slope) else 0
            evidence[name] = (n, n)
    parameters = []
    for name in PARAMETERS:
        estimate, low, high, identified = fitted[name]
        parameters.append({
            "agent": agent, "agent_kind": kind, "parameter": name,
            "estimate": None if np.isnan(estimate) else float(estimate),
            "ci_low": None if np.isnan(low) else float(low),
            "ci_high": None if np.isnan(high) else float(high),
            "identified": int(bool(identified)), "n_trials": evidence[name][0],
            "n_events": evidence[name][1]})
    comparison = []
    if compare:
        scores = held_out_scores([t for t in usable if t.sum() > 0])
        finite = {m: v[0] for m, v in scores.items() if np.isfinite(v[0])}
        best = max(finite, key=finite.get) if finite else None
        for model in MODELS:
            loglik, n = scores[model]
            comparison.append({
                "agent": agent, "agent_kind": kind, "model": model,
                "n_parameters": N_PARAMETERS[model], "n_trials": revisit_trials,
                "n_touches": n, "loglik": None if not np.isfinite(loglik) else loglik,
                "loglik_per_touch": None if not np.isfinite(loglik) or n == 0 else loglik / n,
                "best": int(model == best)})
    return parameters, comparison


def _difficulty(trials: pd.DataFrame, rows: pd.DataFrame,
                similarity: pd.DataFrame | None, source: str | None) -> np.ndarray | None:
    """Each visit row's layout difficulty, standardised over the participant's trials (as
    the simulator does over the trials it makes)."""
    if similarity is None:
        return None
    from study.simulate import layout_difficulty

    ordered = trials.sort_values(["session", "trial"]).reset_index(drop=True)
    try:
        z = layout_difficulty(ordered, similarity)
    except DesignError as exc:
        raise DesignError(f"{source}: {exc}" if source else str(exc)) from None
    where = {(str(s), int(t)): i for i, (s, t) in enumerate(zip(ordered["session"],
                                                                 ordered["trial"],
                                                                 strict=True))}
    return np.array([z[where[(str(s), int(t))]] for s, t in zip(rows["session"], rows["trial"],
                                                                 strict=True)])


def fit_visits(trials: pd.DataFrame, visits: pd.DataFrame,
               similarity: pd.DataFrame | None = None, *, intervals: bool = True,
               compare: bool = True, similarity_source: str | None = None
               ) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Fit every participant of ``visits`` (:func:`~study.exploration.sequences.trial_visits`).

    Parameters
    ----------
    trials : pandas.DataFrame
        The participants' trials records (every trial, for the layouts' difficulty).
    visits : pandas.DataFrame
        Their trials with visits.
    similarity : pandas.DataFrame, optional
        Fabric-similarity matrix (as ``tart simulate participants --similarity``): the
        layouts' difficulty, so the touches' slope can be estimated.
    intervals, compare
        As in :func:`fit_participant`.
    similarity_source : str, optional
        Named in an error about the similarity matrix.

    Returns
    -------
    (pandas.DataFrame, pandas.DataFrame)
        The parameters (:data:`~protocols.exploration.EXPLORATION`'s columns) and the model
        comparison (:data:`~protocols.exploration.EXPLORATION_MODELS`'s), by participant.
    """
    parameters: list[dict] = []
    comparison: list[dict] = []
    for agent, rows in visits.groupby("agent", sort=True):
        own = trials[trials["agent"].astype(str) == str(agent)]
        z = _difficulty(own, rows, similarity, similarity_source)
        p, c = fit_participant(rows.reset_index(drop=True), z, intervals, compare)
        parameters += p
        comparison += c
    return (pd.DataFrame(parameters, columns=EXPLORATION.column_names),
            pd.DataFrame(comparison, columns=EXPLORATION_MODELS.column_names))


def fit_folder(data_dir: str | Path, similarity: pd.DataFrame | None = None,
               touches: str = "prefer-video", *, intervals: bool = True,
               compare: bool = True, similarity_source: str | None = None
               ) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Fit every participant whose records are under ``data_dir`` (see :func:`fit_visits`).

    Parameters
    ----------
    data_dir : path
        A data folder (participants' ``*_beh.tsv`` and ``*_events.tsv``; robot runs there
        are skipped).
    similarity, intervals, compare, similarity_source
        As in :func:`fit_visits`.
    touches : str
        The touch source per trial (``prefer-video``, ``video``, ``live``).

    Returns
    -------
    (pandas.DataFrame, pandas.DataFrame)
    """
    trials, events = read_participant_records(data_dir)
    visits = trial_visits(trials, events, touches)
    if visits.empty:
        raise TartError(f"{data_dir}: the participants' trials have no touches"
                        + ("" if touches == "prefer-video" else f" coded {touches}"))
    return fit_visits(trials, visits, similarity, intervals=intervals, compare=compare,
                      similarity_source=similarity_source)


def write_fit(path: str | Path, parameters: pd.DataFrame, comparison: pd.DataFrame,
              provenance: dict[str, Any] | None = None) -> tuple[Path, Path]:
    """Write the fit file and its model comparison beside it, each with its sidecar.

    Both are validated before either is written (:func:`protocols.write_table`), the
    comparison first, so the fit file — what the robot and the report look for — is only
    there when both are.
    """
    path = Path(path)
    if path.suffix != ".tsv":
        raise TartError(f"--out {path}: a fit file is a .tsv (e.g. "
                        "DATA/derivatives/exploration/task-fabric4afc_exploration.tsv)")
    description = {"Parameters": PARAMETERS, "Models": MODELS,
                   "Intervals": "95 % profile likelihood (chi-square 1 df), cut at the "
                                "parameter's range"}
    if path.parent.parent.name == "derivatives":  # DATA/derivatives/<name>/: a BIDS one
        ensure_derivative(path.parent, "TART exploration fits",
                          "the exploration model fitted to each participant (tart fit "
                          "exploration)", _README, _IGNORED)
    other = write_table(models_path(path), comparison, EXPLORATION_MODELS, provenance,
                        description)
    return write_table(path, parameters, EXPLORATION, provenance, description), other
