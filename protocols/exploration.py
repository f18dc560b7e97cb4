"""The exploration model's next-visit rule, and the record of a participant's fitted parameters.

The behavioural model of ``study/simulate.py`` (step 5 of its docstring) says how a
participant moves between the five objects of a trial: first one visit of every object
(the reference, then the comparisons left to right or, a personal habit, right to left),
then, visit after visit, back to the reference with probability ``revisit_reference``,
else to the comparison finally chosen with probability ``revisit_chosen``, else to
another comparison drawn from the participant's positional preference ``w``; never the
same object twice in a row.

Three parts of the suite speak this rule: the simulator draws visits with it
(``study.simulate``), the fit (``study.exploration``) scores recorded visits with its
probabilities, and the robot strategy ``human`` (``robot.strategies.human``) plays it
with a participant's fitted parameters, its current prediction standing for "the
comparison finally chosen". The wings never import each other, so the rule lives here,
on the ground floor, once, in its two forms — :func:`next_visit_probabilities` and
:func:`draw_next_visit`, which draws exactly the random numbers the simulator always drew
(its records are unchanged, ``tests/study/test_simulate.py``) — as does the schema of the
fit file both wings read (:data:`EXPLORATION`, :data:`EXPLORATION_MODELS`): like the
record types, it is part of the contract between them. It is pure arithmetic on a
handful of numbers; the likelihood, the optimiser and the intervals stay in ``study``.

The rule
--------
For the chosen comparison ``c`` (1-4) the one-shot proposal is

``q(0) = r``, ``q(c) = (1 - r) s``, ``q(j) = (1 - r)(1 - s) w_j / sum_{k != c} w_k`` for
the other comparisons ``j``,

with ``r = revisit_reference``, ``s = revisit_chosen``; a proposal of the object touched
last is drawn again (never twice in a row), so the next visit after object ``l`` is
``q(o) / (1 - q(l))`` for ``o != l``, and 0 for ``l`` itself.

Examples
--------
>>> p = next_visit_probabilities(0.2, 0.5, [0.25, 0.25, 0.25, 0.25], chosen=2, last=0)
>>> p.round(4).tolist()  # after the reference: the chosen 2 half the time, the others alike
[0.0, 0.1667, 0.5, 0.1667, 0.1667]
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from protocols.errors import RecordError, TartError
from protocols.records import N_COMPARISONS, OBJECTS, TableSchema, _col

__all__ = [
    "EXPLORATION",
    "EXPLORATION_MODELS",
    "EXPLORATION_SUFFIX",
    "MODELS",
    "OPENINGS",
    "PARAMETERS",
    "ExplorationModelScore",
    "ExplorationParameter",
    "Explorer",
    "draw_next_visit",
    "explorer",
    "models_path",
    "next_visit_probabilities",
    "opening",
    "proposal_table",
    "read_explorers",
    "transition_table",
    "visit_proposal",
]

OPENINGS: dict[str, tuple[int, ...]] = {"left_to_right": (0, 1, 2, 3, 4),
                                        "right_to_left": (0, 4, 3, 2, 1)}
"""The two first-visit orders of the model: the reference, then the comparisons in a sweep."""


def opening(right_to_left: bool) -> tuple[int, ...]:
    """The first visits of a trial: the reference, then the comparisons swept one way.

    >>> opening(False), opening(True)
    ((0, 1, 2, 3, 4), (0, 4, 3, 2, 1))
    """
    return OPENINGS["right_to_left" if right_to_left else "left_to_right"]


def _others(chosen: int) -> list[int]:
    return [p for p in range(1, N_COMPARISONS + 1) if p != chosen]


def proposal_table(revisit_reference: float, revisit_chosen: float,
                   preference: Sequence[float]) -> np.ndarray:
    """The one-shot proposal ``q`` of the next object for every chosen comparison.

    Parameters
    ----------
    revisit_reference : float
        ``r``: probability of proposing the reference.
    revisit_chosen : float
        ``s``: probability of proposing the chosen comparison when not the reference.
    preference : sequence of float
        ``w_1..w_4``: the positional preference (non-negative; only the ratios among the
        comparisons other than the chosen one matter).

    Returns
    -------
    numpy.ndarray
        ``[4, 5]``: row ``c - 1`` is ``q(0..4)`` when comparison ``c`` is the chosen one;
        each row sums to 1. When every other comparison has weight 0 they share the rest
        alike.

    Examples
    --------
    >>> proposal_table(0.2, 0.5, [1, 0, 3, 0])[1].round(3).tolist()  # comparison 2 chosen
    [0.2, 0.1, 0.4, 0.3, 0.0]
    """
    w = np.asarray(preference, dtype=np.float64)
    if w.shape != (N_COMPARISONS,):
        raise ValueError(f"preference must hold {N_COMPARISONS} weights, got shape {w.shape}")
    r, s = float(revisit_reference), float(revisit_chosen)
    others = np.broadcast_to(w, (N_COMPARISONS, N_COMPARISONS)) * (1.0 - np.eye(N_COMPARISONS))
    totals = others.sum(axis=1, keepdims=True)
    alike = (1.0 - np.eye(N_COMPARISONS)) / (N_COMPARISONS - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        shares = np.where(totals > 0, others / np.where(totals > 0, totals, 1.0), alike)
    q = np.empty((N_COMPARISONS, len(OBJECTS)))
    q[:, 0] = r
    q[:, 1:] = (1.0 - r) * (1.0 - s) * shares + (1.0 - r) * s * np.eye(N_COMPARISONS)
    return q


def transition_table(proposal: np.ndarray) -> np.ndarray:
    """Next-visit probabilities from proposals: never the object visited last.

    Parameters
    ----------
    proposal : numpy.ndarray
        ``[..., 5]`` proposals (e.g. :func:`proposal_table`'s ``[4, 5]``).

    Returns
    -------
    numpy.ndarray
        ``[..., 5, 5]``: ``[..., l, o] = q(o) / (1 - q(l))`` for ``o != l`` and 0 for
        ``o == l``. When ``q(l) = 1`` (the proposal can only repeat ``l``; the simulator
        would never end) the four other objects share alike.

    Examples
    --------
    >>> transition_table(np.array([0.2, 0.1, 0.4, 0.3, 0.0]))[2].round(3).tolist()
    [0.333, 0.167, 0.0, 0.5, 0.0]
    """
    q = np.asarray(proposal, dtype=np.float64)
    n = q.shape[-1]
    not_last = 1.0 - np.eye(n)
    moves = q[..., None, :] * not_last  # [..., l, o]
    totals = moves.sum(axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(totals > 0, moves / np.where(totals > 0, totals, 1.0),
                        not_last / (n - 1))


def visit_proposal(revisit_reference: float, revisit_chosen: float,
                   preference: Sequence[float], chosen: int) -> np.ndarray:
    """The one-shot proposal ``q`` of the next object when ``chosen`` is the chosen comparison.

    Parameters
    ----------
    revisit_reference, revisit_chosen, preference
        As in :func:`proposal_table`.
    chosen : int
        The comparison (1-4) finally chosen (for the robot: its current prediction).

    Returns
    -------
    numpy.ndarray
        ``[5]``: ``q(0..4)``, summing to 1.

    Examples
    --------
    >>> visit_proposal(0.2, 0.5, [1, 0, 3, 0], chosen=2).round(3).tolist()
    [0.2, 0.1, 0.4, 0.3, 0.0]
    """
    if not 1 <= int(chosen) <= N_COMPARISONS:
        raise ValueError(f"chosen must be a comparison 1-{N_COMPARISONS}, got {chosen!r}")
    return proposal_table(revisit_reference, revisit_chosen, preference)[int(chosen) - 1]


def next_visit_probabilities(revisit_reference: float, revisit_chosen: float,
                             preference: Sequence[float], chosen: int, last: int) -> np.ndarray:
    """Probabilities of the next visit after object ``last``: the proposal, never ``last``.

    Parameters
    ----------
    revisit_reference, revisit_chosen, preference, chosen
        As in :func:`visit_proposal`.
    last : int
        The object (0-4) visited last.

    Returns
    -------
    numpy.ndarray
        ``[5]``: ``q(o) / (1 - q(last))`` for ``o != last``, 0 for ``last``
        (:func:`transition_table`).

    Examples
    --------
    >>> next_visit_probabilities(0.2, 0.5, [1, 0, 3, 0], chosen=2, last=2).round(3).tolist()
    [0.333, 0.167, 0.0, 0.5, 0.0]
    """
    if not 0 <= int(last) < len(OBJECTS):
        raise ValueError(f"last must be an object 0-{len(OBJECTS) - 1}, got {last!r}")
    q = visit_proposal(revisit_reference, revisit_chosen, preference, chosen)
    return transition_table(q)[int(last)]


def draw_next_visit(rng: np.random.Generator, revisit_reference: float, revisit_chosen: float,
                    preference: Sequence[float], chosen: int, last: int) -> int:
    """Draw the next visit by the rule, as the simulator always has (same random numbers).

    A proposal is drawn — ``rng.random() < r``: the reference; else ``rng.random() < s``:
    the chosen comparison; else another comparison by ``rng.choice`` with the preference —
    and drawn again while it is ``last``. Its outcomes follow
    :func:`next_visit_probabilities` (``tests/protocols/test_exploration.py``).

    Parameters
    ----------
    rng : numpy.random.Generator
        The draws' source.
    revisit_reference, revisit_chosen, preference, chosen, last
        As in :func:`next_visit_probabilities`.

    Returns
    -------
    int
        The next object, 0-4, never ``last``.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> [draw_next_visit(rng, 0.2, 0.8, [0.25] * 4, chosen=3, last=3) for _ in range(6)]
    [0, 0, 2, 1, 0, 0]
    """
    q = visit_proposal(revisit_reference, revisit_chosen, preference, chosen)
    if not 0 <= int(last) < len(OBJECTS):
        raise ValueError(f"last must be an object 0-{len(OBJECTS) - 1}, got {last!r}")
    if q[int(last)] >= 1.0:  # the draw below would never end
        return int(rng.choice([o for o in OBJECTS if o != int(last)]))
    w = np.asarray(preference, dtype=np.float64)
    others = _others(int(chosen))
    weights = w[[p - 1 for p in others]]
    total = float(weights.sum())
    p_others = weights / total if total > 0 else np.full(len(others), 1.0 / len(others))
    while True:
        if rng.random() < revisit_reference:
            target = 0
        elif rng.random() < revisit_chosen:
            target = int(chosen)
        else:
            target = int(rng.choice(others, p=p_others))
        if target != int(last):
            return target


# --------------------------------------------------------------------------- the fit file

PARAMETERS: dict[str, str] = {
    "right_to_left": "Share of right-to-left first sweeps (0 4 3 2 1) among the trials "
                     "opening with a sweep (0 1 2 3 4 or 0 4 3 2 1)",
    "other_opening": "Share of trials whose first visits are no sweep (outside the model's "
                     "first-visit rule; their later visits still follow the revisit rule)",
    "revisit_reference": "r: probability that a later visit proposes the reference",
    "revisit_chosen": "s: probability that a later visit not to the reference proposes the "
                      "comparison finally chosen",
    "preference_1": "w_1: positional preference for comparison 1 among the comparisons "
                    "not chosen (w_1..w_4 sum to 1)",
    "preference_2": "w_2: positional preference for comparison 2",
    "preference_3": "w_3: positional preference for comparison 3",
    "preference_4": "w_4: positional preference for comparison 4",
    "touches_mean": "m: mean touches per trial at average difficulty (before rounding and "
                    "the 5-9 clip)",
    "touches_slope": "Touches added per SD of layout difficulty (needs a fabric-similarity "
                     "matrix; n/a without one)",
    "touches_noise_sd": "SD of a trial's touch count around its expectation (before rounding "
                        "and the clip)",
}
"""The fitted parameters, in the fit file's order, and what each means."""

MODELS: dict[str, str] = {
    "uniform": "the next object uniform over the four not touched last (no parameter)",
    "position": "a fixed preference over the five places (4 parameters)",
    "leader": "the reference with r, the chosen comparison with s, the rest alike "
              "(2 parameters)",
    "full": "the model: r, s and a positional preference among the comparisons not chosen "
            "(5 parameters)",
}
"""The next-visit models compared by held-out log-likelihood, simplest first."""


@dataclass(frozen=True)
class ExplorationParameter:
    """One fitted parameter of one participant (``*_exploration.tsv``)."""

    agent: str = _col("label", "Participant label")
    agent_kind: str = _col("enum", "A person or a simulated (model-made) participant",
                           levels=("human", "simulated"))
    parameter: str = _col("enum", "The model's parameter (see the sidecar's Parameters)",
                          levels=tuple(PARAMETERS))
    estimate: float | None = _col("float", "Maximum-likelihood estimate (n/a: not estimable "
                                  "from these records)", nullable=True)
    ci_low: float | None = _col("float", "Lower end of the 95 % profile-likelihood interval",
                                nullable=True)
    ci_high: float | None = _col("float", "Upper end of the 95 % profile-likelihood interval",
                                 nullable=True)
    identified: int = _col("int", "1 if the interval is narrower than the parameter's range "
                           "(the records pin it down), else 0", minimum=0, maximum=1)
    n_trials: int = _col("int", "Trials that informed the parameter", minimum=0)
    n_events: int = _col("int", "Observations that informed it: openings, later visits or "
                         "touch counts", minimum=0)


@dataclass(frozen=True)
class ExplorationModelScore:
    """One next-visit model's held-out fit to one participant (``*_explorationmodels.tsv``)."""

    agent: str = _col("label", "Participant label")
    agent_kind: str = _col("enum", "A person or a simulated (model-made) participant",
                           levels=("human", "simulated"))
    model: str = _col("enum", "The next-visit model (see the sidecar's Models)",
                      levels=tuple(MODELS))
    n_parameters: int = _col("int", "Free parameters of the model", minimum=0)
    n_trials: int = _col("int", "Trials held out one at a time", minimum=0)
    n_touches: int = _col("int", "Later visits scored (after the first visit of every object)",
                          minimum=0)
    loglik: float | None = _col("float", "Held-out log-likelihood of those visits, each trial "
                                "scored by the model fitted to the others", nullable=True,
                                maximum=0, units="nat")
    loglik_per_touch: float | None = _col("float", "loglik / n_touches", nullable=True,
                                          maximum=0, units="nat")
    best: int = _col("int", "1 for the model with the highest held-out log-likelihood",
                     minimum=0, maximum=1)


EXPLORATION = TableSchema("exploration", "exploration", ExplorationParameter,
                          ("agent", "parameter"))
"""The fit file: one row per participant and parameter (``tart fit exploration``)."""
EXPLORATION_MODELS = TableSchema("explorationmodels", "explorationmodels",
                                 ExplorationModelScore, ("agent", "model"))
"""The model comparison written beside the fit file."""
EXPLORATION_SUFFIX = f"_{EXPLORATION.suffix}.tsv"
"""How a fit file's name ends; the model comparison's is ``_explorationmodels.tsv``."""


@dataclass(frozen=True)
class Explorer:
    """What the robot needs of a participant's fit: the next-visit rule's parameters."""

    agent: str
    revisit_reference: float
    revisit_chosen: float
    preference: tuple[float, float, float, float]
    right_to_left: float | None = None

    def probabilities(self, chosen: int, last: int) -> np.ndarray:
        """:func:`next_visit_probabilities` with these parameters."""
        return next_visit_probabilities(self.revisit_reference, self.revisit_chosen,
                                        self.preference, chosen, last)

    def draw(self, rng: np.random.Generator, chosen: int, last: int) -> int:
        """:func:`draw_next_visit` with these parameters."""
        return draw_next_visit(rng, self.revisit_reference, self.revisit_chosen,
                               self.preference, chosen, last)


def models_path(fit_path: str | Path) -> Path:
    """The model comparison's file beside a fit file (``..._exploration.tsv`` →
    ``..._explorationmodels.tsv``; any other ``X.tsv`` → ``Xmodels.tsv``).

    >>> models_path("d/task-fabric4afc_exploration.tsv").name
    'task-fabric4afc_explorationmodels.tsv'
    """
    path = Path(fit_path)
    return path.with_name(path.name.removesuffix(".tsv") + "models.tsv")


def read_explorers(path: str | Path) -> dict[str, Explorer]:
    """Every participant's next-visit parameters from a fit file.

    Parameters
    ----------
    path : str or Path
        A fit file (``tart fit exploration``), validated against :data:`EXPLORATION`.

    Returns
    -------
    dict
        Agent label → :class:`Explorer`, for each participant whose revisit parameters
        were estimated (a participant without later visits has none and is left out).

    Raises
    ------
    protocols.RecordError
        The file is missing or malformed (file, row and column named).
    """
    from protocols.tsv import read_table

    frame = read_table(path, EXPLORATION)
    explorers: dict[str, Explorer] = {}
    for agent, rows in frame.groupby("agent", sort=True):
        values = dict(zip(rows["parameter"].astype(str), rows["estimate"], strict=True))
        needed = ["revisit_reference", "revisit_chosen",
                  *(f"preference_{i}" for i in range(1, N_COMPARISONS + 1))]
        if any(name not in values or values[name] != values[name] for name in needed):
            continue  # NaN: not estimable from these records
        preference = tuple(float(values[f"preference_{i}"]) for i in range(1, 5))
        if not all(0.0 <= v <= 1.0 for v in (values["revisit_reference"],
                                             values["revisit_chosen"], *preference)):
            raise RecordError([f"{path}: participant {agent}: a probability outside [0, 1]"])
        rtl = values.get("right_to_left")
        explorers[str(agent)] = Explorer(
            str(agent), float(values["revisit_reference"]), float(values["revisit_chosen"]),
            preference,  # type: ignore[arg-type]
            None if rtl is None or rtl != rtl else float(rtl))
    return explorers


def explorer(path: str | Path, participant: str) -> Explorer:
    """One participant's :class:`Explorer` from a fit file, or a one-line error naming both.

    >>> explorer("no/such_exploration.tsv", "01")
    Traceback (most recent call last):
    ...
    protocols.errors.RecordError: no/such_exploration.tsv: no such file
    """
    found = read_explorers(path)
    if participant not in found:
        names = ", ".join(sorted(found)) or "none"
        raise TartError(f"{path}: no fitted next-visit parameters for participant "
                        f"{participant!r} (participants: {names})")
    return found[participant]
