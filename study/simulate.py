"""Simulated participants: model-made session records for a study design.

``tart simulate participants --design DIR --n 10 --seed S --out DATA`` writes,
for the first ``n`` participant orders of a design, the records a real session
writes (trials, touches with dwell times, the sidecar's response history with
an occasional correction) with ``agent_kind = simulated`` and the label
``sim<participant>`` — so a robot can be matched to them and the analysis can
show the whole human–robot comparison before a single person is tested. They
are never humans: every table and figure of ``tart analyze`` keeps them in
their own group, "Simulated participants".

The behavioural model
---------------------
Its defaults come from the human study of the paper (Böhm et al. 2024,
section IV-C, see ``docs/architecture.md``): 10 participants, 32 trials each,
accuracy 66.88 % ± 16.93 % across participants (the "Humans" column of the
paper's table of final accuracies, label ``table:experiment_acc``: the table
the suite's report calls Table II; the abstract rounds the mean to 66.9 %, the
default ``accuracy_mean`` 0.669), 5–9 touches per trial with more on harder
layouts (its touches-per-trial figure), personal exploration strategies
(inter-participant Jensen–Shannon distances "around 0.2 and higher"), the
most-touched comparison is the chosen one in 63.75 % of trials.

For participant ``p`` and trial ``t`` (reference ``r``, distractors ``d_j``):

1. **Layout difficulty.** ``S`` is a fabric-similarity matrix (a confusion
   matrix: reference × chosen counts, as ``tart analyze`` writes; or any
   non-negative pair similarity such as the texture-feature 2AFC error of
   ``tart robot difficulty``), its diagonal dropped and each row normalised
   to sum to 1. ``c_t = sum_j S[r, d_j]``; ``z_t`` is ``c_t`` standardised over
   the design's trials (0 when all layouts are alike, e.g. without ``S``).
2. **Ability.** ``a_p ~ Normal(accuracy_mean, s)``, clipped to [0.3, 0.98],
   where ``s² = accuracy_sd² − v``: ``accuracy_sd`` is the SD of the
   participants' *observed* accuracies, and ``v`` the binomial variance that
   ``n_trials`` trials alone add (``mean(p_t (1 − p_t)) / n_trials``); ``s = 0``
   when ``accuracy_sd`` is below that floor. For the paper's 32 trials at
   66.9 % the floor is ``sqrt(0.669 · 0.331 / 32)`` = 8.3 points, so of its
   16.93 % about ``sqrt(16.93² − 8.3²)`` = 14.7 points are real differences
   between participants (the clip to [0.3, 0.98] trims the observed SD to
   about 16.5 %). ``theta_p`` solves
   ``mean_t sigmoid(theta_p − difficulty_slope · z_t) = a_p``.
3. **Answer.** Correct with probability ``sigmoid(theta_p − difficulty_slope · z_t)``;
   a wrong answer picks distractor ``j`` with probability ``∝ S[r, d_j] + 0.05``
   (fabrics that are alike are mistaken for each other).
4. **Touch count.** ``n_t = clip(round(Normal(m_p + touches_slope · z_t,
   touches_noise_sd)), 5, 9)`` with ``m_p ~ Normal(touches_mean, touches_sd)``.
5. **Touch sequence.** First one visit of every object: the reference, then
   the comparisons left to right or (a personal habit, probability
   ``right_to_left``) right to left. Each further visit goes back to the
   reference with probability ``revisit_reference``, else to the answer
   finally given with probability ``revisit_chosen``, else to another
   comparison drawn from the participant's positional preference
   ``w_p ~ Dirichlet(style_concentration)``; never twice in a row.
6. **Dwell.** A visit of object ``o`` lasts
   ``b_p · u_p[o] · LogNormal(0, dwell_noise_sd)`` seconds with
   ``b_p ~ LogNormal(ln dwell_median, dwell_person_sd)`` and personal object
   weights ``u_p[o] ~ LogNormal(0, dwell_object_sd)``; visits are
   ``Uniform(0.2, 0.6)`` s apart and the answer comes
   ``LogNormal(ln 1.5, 0.4)`` s after the last one (the response time).
7. **Corrections.** With probability ``correction_rate`` a trial's answer was
   first confirmed as another comparison and then corrected (the sidecar's
   ``Responses`` history holds both, as a real session's does).
8. **Video coding.** With probability ``video_share`` a trial also carries
   touches coded from video (``source = video``: the same visits with onsets
   and durations jittered by ``Normal(0, 0.08)`` s), as after
   ``tart coding import``.

Every participant's draws come from ``numpy.random.default_rng([seed, index])``
(the participant's position in the design), so a participant's records do not
depend on how many others are simulated. The defaults reproduce the paper's
figures on the demo's design (``tests/study/test_simulate.py`` checks a
large sample against the parameters).

The parameters are one pydantic model, :class:`SimulationModel`, and the
command's options another, :class:`SimulateSettings`, both in
:mod:`study.simulate_settings` (each range declared once, checked before any
work).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy.optimize import brentq
from scipy.special import expit

from protocols import TOUCHES, TRIALS, DesignError, TartError, human_path, write_table
from protocols.dataset import ensure_dataset, read_participants, register_participant
from study.simulate_settings import SimulateSettings, SimulationModel

__all__ = ["SimulateSettings", "SimulationModel", "layout_difficulty", "simulate_participant",
           "simulate_participants"]

_COMPARISONS = [f"comparison_{i}" for i in range(1, 5)]


def layout_difficulty(design: pd.DataFrame, similarity: pd.DataFrame | None) -> np.ndarray:
    """Standardised confusability ``z_t`` of every trial of a design (step 1 of the model).

    Parameters
    ----------
    design : pandas.DataFrame
        Rows with ``reference``, ``comparison_1..4`` and ``match_position``.
    similarity : pandas.DataFrame or None
        Square fabric × fabric matrix (rows = reference); the diagonal is dropped
        and rows are normalised. ``None``: every layout is equally hard (zeros).

    Returns
    -------
    numpy.ndarray
        One value per row, mean 0 and SD 1 over the rows (zeros when all are alike).

    Examples
    --------
    >>> import pandas as pd
    >>> s = pd.DataFrame([[0, 3, 1, 0, 0], [1, 0, 1, 1, 1], [1, 1, 0, 1, 1],
    ...                   [1, 1, 1, 0, 1], [1, 1, 1, 1, 0]], index=list("ABCDE"),
    ...                  columns=list("ABCDE"))
    >>> d = pd.DataFrame({"reference": ["A", "A"], "comparison_1": ["A", "A"],
    ...                   "comparison_2": ["B", "C"], "comparison_3": ["D", "D"],
    ...                   "comparison_4": ["E", "E"], "match_position": [1, 1]})
    >>> layout_difficulty(d, s).round(4).tolist()
    [1.0, -1.0]
    """
    if similarity is None or design.empty:
        return np.zeros(len(design))
    fabrics = set(design["reference"].astype(str))
    for column in _COMPARISONS:
        fabrics |= set(design[column].astype(str))
    missing = sorted(fabrics - set(similarity.index))
    if missing:
        raise DesignError(f"the fabric-similarity matrix has no row for {missing[0]} (a fabric "
                          "of the design)")
    s = similarity.astype("float64").copy()
    values = s.to_numpy(copy=True)
    np.fill_diagonal(values, 0.0)
    s = pd.DataFrame(values, index=s.index, columns=s.columns)
    totals = s.sum(axis=1)
    s = s.div(totals.where(totals > 0, 1.0), axis=0)
    layout = design[_COMPARISONS].astype(str).to_numpy()
    refs = design["reference"].astype(str).to_numpy()
    match = design["match_position"].to_numpy(np.int64) - 1
    c = np.array([sum(float(s.at[refs[t], layout[t, j]]) for j in range(4) if j != match[t])
                  for t in range(len(design))])
    sd = c.std()
    return (c - c.mean()) / sd if sd > 1e-12 else np.zeros(len(design))


def _ability_sd(model: SimulationModel, p: np.ndarray) -> float:
    floor = float(np.mean(p * (1 - p)) / len(p))
    return math.sqrt(max(model.accuracy_sd ** 2 - floor, 0.0))


def _theta(target: float, z: np.ndarray, slope: float) -> float:
    return float(brentq(lambda th: float(np.mean(expit(th - slope * z))) - target, -20, 20))


def simulate_participant(design: pd.DataFrame, label: str, index: int, seed: int,
                         model: SimulationModel | None = None,
                         similarity: pd.DataFrame | None = None,
                         session: str = "01") -> tuple[pd.DataFrame, pd.DataFrame, list[dict]]:
    """One simulated participant's trials, touches and response history (nothing written).

    Parameters
    ----------
    design : pandas.DataFrame
        The participant's design rows (``trial``, ``design_trial``, the layout).
    label : str
        The agent label of the records (e.g. ``sim01``).
    index : int
        The participant's position in the design: with ``seed`` it seeds the draws.
    seed : int
        Simulation seed.
    model : SimulationModel, optional
        Model parameters (default: the paper's).
    similarity : pandas.DataFrame, optional
        Fabric-similarity matrix (see :func:`layout_difficulty`).
    session : str
        Session label.

    Returns
    -------
    (trials, touches, responses)
        Frames in the trials and touches record formats, and the ``Responses``
        history (every confirmation and correction) for the sidecar.

    Examples
    --------
    >>> from study.design import canonical_design
    >>> d = canonical_design(["A", "B", "C", "D", "E"], seed=1).assign(trial=range(1, 21))
    >>> trials, touches, _ = simulate_participant(d, "sim01", 0, seed=3)
    >>> len(trials), bool(trials["n_touches"].between(5, 9).all())
    (20, True)
    """
    model = model or SimulationModel()
    design = design.sort_values("trial").reset_index(drop=True)
    rng = np.random.default_rng([int(seed), int(index)])
    z = layout_difficulty(design, similarity)
    slope = model.difficulty_slope
    base_p = expit(_theta(model.accuracy_mean, z, slope) - slope * z)
    ability = float(np.clip(rng.normal(model.accuracy_mean, _ability_sd(model, base_p)),
                            0.3, 0.98))
    theta = _theta(ability, z, slope)
    touches_mean = rng.normal(model.touches_mean, model.touches_sd)
    reverse = rng.random() < model.right_to_left
    preference = rng.dirichlet(np.full(4, model.style_concentration))
    dwell_base = math.exp(rng.normal(math.log(model.dwell_median), model.dwell_person_sd))
    # math.exp, not np.exp: numpy's AVX-512 exp differs in the last bit (see
    # robot.fabrics.structures.log_uniform)
    dwell_object = np.array([math.exp(v) for v in rng.normal(0.0, model.dwell_object_sd, 5)])
    sim = _similarity_rows(similarity)

    trials, touches, responses = [], [], []
    seq = 0
    for t, row in design.iterrows():
        layout = [str(row[c]) for c in _COMPARISONS]
        match = int(row["match_position"])
        correct = bool(rng.random() < expit(theta - slope * z[t]))
        if correct:
            response = match
        else:
            others = [p for p in range(1, 5) if p != match]
            weights = np.array([sim(str(row["reference"]), layout[p - 1]) + 0.05
                                for p in others])
            response = int(rng.choice(others, p=weights / weights.sum()))
        n = int(np.clip(round(rng.normal(touches_mean + model.touches_slope * z[t],
                                         model.touches_noise_sd)), 5, 9))
        visits = [0, *([4, 3, 2, 1] if reverse else [1, 2, 3, 4])]
        while len(visits) < n:
            if rng.random() < model.revisit_reference:
                target = 0
            elif rng.random() < model.revisit_chosen:
                target = response
            else:
                others = [p for p in range(1, 5) if p != response]
                w = preference[[p - 1 for p in others]]
                target = int(rng.choice(others, p=w / w.sum()))
            if target != visits[-1]:
                visits.append(target)
        clock = 0.0
        live = []
        for obj in visits:
            duration = dwell_base * dwell_object[obj] * math.exp(
                rng.normal(0.0, model.dwell_noise_sd))
            live.append((round(clock, 3), round(duration, 3), obj))
            clock += duration + rng.uniform(0.2, 0.6)
        response_time = round(clock + math.exp(rng.normal(math.log(1.5), 0.4)), 3)
        trial = int(row["trial"])
        for onset, duration, obj in live:
            touches.append({"agent": label, "session": session, "trial": trial,
                            "onset": onset, "duration": duration, "object": obj,
                            "source": "live"})
        if rng.random() < model.video_share:
            for onset, duration, obj in live:
                jitter_on = rng.normal(0.0, 0.08)
                jitter_len = rng.normal(0.0, 0.08)
                touches.append({"agent": label, "session": session, "trial": trial,
                                "onset": round(max(0.0, onset + jitter_on), 3),
                                "duration": round(max(0.05, duration + jitter_len), 3),
                                "object": obj, "source": "video"})
        if rng.random() < model.correction_rate:
            first = int(rng.choice([p for p in range(1, 5) if p != response]))
            responses.append({"trial": trial, "kind": "confirm", "response": first,
                              "seq": seq, "wall": None})
            responses.append({"trial": trial, "kind": "correct", "response": response,
                              "previous": first, "seq": seq + 1, "wall": None})
            seq += 2
        else:
            responses.append({"trial": trial, "kind": "confirm", "response": response,
                              "seq": seq, "wall": None})
            seq += 1
        trials.append({"agent": label, "agent_kind": "simulated", "strategy": None,
                       "matched_to": None, "session": session, "trial": trial,
                       "design_trial": int(row["design_trial"]),
                       "reference": str(row["reference"]),
                       **{c: layout[i] for i, c in enumerate(_COMPARISONS)},
                       "match_position": match, "response": response,
                       "correct": int(response == match), "n_touches": len(visits),
                       "response_time": response_time})
    return (pd.DataFrame(trials), pd.DataFrame(touches, columns=TOUCHES.column_names),
            responses)


def _similarity_rows(similarity: pd.DataFrame | None):
    if similarity is None:
        return lambda a, b: 1.0
    s = similarity.astype("float64")
    totals = s.sum(axis=1) - pd.Series(np.diag(s.to_numpy()), index=s.index)

    def value(a: str, b: str) -> float:
        total = float(totals.get(a, 0.0))
        return float(s.at[a, b]) / total if total > 0 and a != b else 0.0

    return value


def simulate_participants(design_dir: str | Path, n: int, seed: int, out: str | Path,
                          model: SimulationModel | None = None,
                          similarity: pd.DataFrame | None = None,
                          prefix: str = "sim", session: str = "01",
                          provenance: dict[str, Any] | None = None,
                          trials: int | None = None,
                          similarity_source: str | None = None) -> list[Path]:
    """Simulate the first ``n`` participants of a design and write their session records.

    Everything is checked before the first record is written: ``n`` against the
    design's participant orders, the similarity matrix against its fabrics.

    Parameters
    ----------
    design_dir : path
        A folder written by ``tart design`` (or any folder of ``*_design.tsv``).
    n : int
        Participants to simulate (at most the design's participant orders).
    seed : int
        Simulation seed.
    out : path
        Data folder: records go to ``out/sub-<prefix><label>/ses-<session>/beh/``.
    model : SimulationModel, optional
        Model parameters (default: the paper's).
    similarity : pandas.DataFrame, optional
        Fabric-similarity (confusion) matrix for the layout difficulty and the
        errors (see :func:`layout_difficulty`).
    prefix : str
        Put before the design's participant label to make the agent label.
    session : str
        Session label.
    provenance : dict, optional
        Merged into the sidecars' ``Provenance``.
    trials : int, optional
        Simulate only each participant's first ``trials`` trials (a short session).
    similarity_source : str, optional
        Where the similarity matrix came from, to name in an error (e.g.
        ``--similarity conf.csv``).

    Returns
    -------
    list of Path
        The trials records written, one per participant.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from study.design_files import write_study_design
    >>> root = pathlib.Path(tempfile.mkdtemp())
    >>> _ = write_study_design(["A", "B", "C", "D", "E"], 2, 1, root / "design")
    >>> [p.name for p in simulate_participants(root / "design", 2, 7, root / "data")]
    ['sub-sim01_ses-01_task-fabric4afc_beh.tsv', 'sub-sim02_ses-01_task-fabric4afc_beh.tsv']
    """
    from study.design_files import read_designs

    model = model or SimulationModel()
    if n < 1:
        raise TartError(f"--n must be at least 1, not {n}")
    design = read_designs([design_dir])
    labels = sorted(design["participant"].astype(str).unique())
    if n > len(labels):
        raise TartError(f"{design_dir}: the design has {len(labels)} participant order(s), "
                        f"fewer than --n {n}; make one with tart design --participants {n}")
    if similarity is not None:  # every fabric of the design has a row, before anything is written
        try:
            layout_difficulty(design, similarity)
        except DesignError as exc:
            if similarity_source is None:
                raise
            raise DesignError(f"{similarity_source}: {exc}") from None
    out = Path(out)
    ensure_dataset(out)
    read_participants(out)  # one it could not update stops it before any record is written
    written = []
    for index, label in enumerate(labels[:n]):
        agent = f"{prefix}{label}"
        rows = design[design["participant"].astype(str) == label].sort_values("trial")
        if trials is not None:
            rows = rows.head(max(1, int(trials)))
        done, touches, responses = simulate_participant(rows, agent, index, seed, model,
                                                        similarity, session)
        counts = touches[touches["source"] == "video"].groupby("trial").size()
        video_trials = sorted(int(t) for t in counts.index)
        info = {"simulated": True, "seed": seed, "participant_index": index,
                "design_participant": label, "design": str(design_dir),
                **(provenance or {})}
        description = {"Simulation": {"model": model.model_dump(),
                                      "similarity": None if similarity is None
                                      else "given (see Provenance)"},
                       "Responses": responses,
                       **({"VideoCoding": {"trials": video_trials}} if video_trials else {})}
        write_table(human_path(out, agent, session, "events"), touches, TOUCHES, info)
        written.append(write_table(human_path(out, agent, session, "beh"), done, TRIALS,
                                   info, description))
        register_participant(out, agent, "simulated")
    return written
