"""Explore as a participant does: ``strategies: [{name: human, fit: FILE, participant: "01"}]``.

``FILE`` is a fit of the exploration model (``tart fit exploration DATA``: one row per
participant and parameter, schema :data:`protocols.exploration.EXPLORATION`). Each round
the strategy draws the next object by the model's next-visit rule
(:mod:`protocols.exploration`, the same rule the simulator draws participants' visits with
and the fit scores them by) with that participant's fitted parameters — back to the
reference with ``revisit_reference`` (a new reference sample, as ``reference: choose``
strategies touch it), else to "the comparison finally chosen" with ``revisit_chosen``, else
to another comparison by the participant's positional preference, never the object
touched last — with the robot's current prediction (the comparison of the highest
posterior) standing for the comparison a person ends up choosing.

What the strategy does not copy: the trial loop's initial phase (every object once, left
to right) stays the robot's, so a participant's right-to-left sweep is not played; the
trial ends at the budget (with ``--matched-to``, the participant's own touches of that
trial), not when the model would stop; touch durations are the sensor's.

``participant`` names the participant (their agent label in the fit file). Left out, a run
matched to participants (``tart robot run --matched-to DATA``) plays each participant's own
fit in the runs matched to them (:meth:`Human.matched_params`); any other run must name one.
A relative ``fit`` path is relative to the working folder.

Examples
--------
>>> import numpy as np, tempfile, pathlib
>>> from protocols import write_table
>>> from protocols.exploration import EXPLORATION, PARAMETERS
>>> values = {"revisit_reference": 0.5, "revisit_chosen": 1.0, "preference_1": 0.25,
...           "preference_2": 0.25, "preference_3": 0.25, "preference_4": 0.25}
>>> rows = [{"agent": "01", "agent_kind": "human", "parameter": p, "estimate": values.get(p),
...          "ci_low": None, "ci_high": None, "identified": 1, "n_trials": 1, "n_events": 1}
...         for p in PARAMETERS]
>>> path = pathlib.Path(tempfile.mkdtemp()) / "fit_exploration.tsv"
>>> _ = write_table(path, rows, EXPLORATION)
>>> strategy = Human(fit=str(path), participant="01")
>>> probs = np.array([[[0.1, 0.7, 0.1, 0.1]]])  # the robot's prediction: comparison 2
>>> strategy.reset(seed=0)
>>> [strategy.select(probs) for _ in range(5)]  # s = 1: the leader and the reference in turn
[2, 0, 2, 0, 2]
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import field_validator, model_validator

from protocols.errors import TartError
from protocols.exploration import Explorer, explorer, read_explorers
from protocols.records import OBJECTS
from robot.strategies.base import Strategy, StrategyParams, check_probs, register_strategy

__all__ = ["Human", "HumanParams", "load_explorer"]

_CACHE: dict[tuple[str, int, int], dict[str, Explorer]] = {}


def _explorers(path: str | Path) -> dict[str, Explorer]:
    """The fit file's participants, read once per process (and again when it changes)."""
    resolved = Path(path).resolve()
    stat = os.stat(resolved)
    key = (str(resolved), stat.st_mtime_ns, stat.st_size)
    if key not in _CACHE:
        _CACHE[key] = read_explorers(resolved)
    return _CACHE[key]


def load_explorer(path: str | Path, participant: str) -> Explorer:
    """One participant's fitted next-visit parameters (a one-line error naming the file)."""
    if participant not in _explorers(path):
        explorer(path, participant)  # raises the error naming the participants there
    return _explorers(path)[participant]


class HumanParams(StrategyParams):
    """``fit``: the fit file (``tart fit exploration``); ``participant``: whose fit to play
    (left out: the participant a matched run copies)."""

    fit: str = ""
    participant: str = ""

    @field_validator("fit")
    @classmethod
    def _existing_file(cls, path: str) -> str:
        if not path:
            raise ValueError("give the fit file: {name: human, fit: FILE, participant: LABEL} "
                             "(tart fit exploration DATA writes it)")
        if not Path(path).is_file():
            raise ValueError(f"no fit file {path!r} (relative paths: to the working folder)")
        return path

    @model_validator(mode="after")
    def _participant_in_fit(self) -> HumanParams:
        if self.participant:
            try:
                load_explorer(self.fit, self.participant)
            except TartError as exc:
                raise ValueError(str(exc).splitlines()[0]) from None
        return self


@register_strategy
class Human(Strategy):
    """A participant's fitted exploration, the robot's prediction as the chosen comparison."""

    name = "human"
    order = 11
    Params = HumanParams

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        settings: HumanParams = self.params  # type: ignore[assignment]
        if not settings.fit:
            raise TartError("strategy 'human': give the fit file: {name: human, fit: FILE, "
                            "participant: LABEL} (tart fit exploration DATA writes it)")
        if not settings.participant:
            raise TartError("strategy 'human': name the participant ({name: human, fit: FILE, "
                            "participant: LABEL}) or run it --matched-to the participants")
        self.explorer = load_explorer(settings.fit, settings.participant)
        self.reset()

    @classmethod
    def matched_params(cls, params: dict[str, Any], participant: str) -> dict[str, Any]:
        """In a run matched to ``participant``: that participant's fit unless one is named."""
        return params if params.get("participant") else {**params, "participant": participant}

    @property
    def chooses_reference(self) -> bool:
        """The rule touches the reference again (a new reference sample)."""
        return True

    def reset(self, *, seed: int | None = None) -> None:
        """Start a trial: the initial phase touched every object once, object 4 last."""
        super().reset(seed=seed)
        self.last = len(OBJECTS) - 1

    @staticmethod
    def prediction(probs: np.ndarray) -> int:
        """The robot's answer now: the comparison (1-4) of the highest mean posterior."""
        mean = check_probs(probs).mean(axis=(0, 1))
        return int(np.argmax(mean)) + 1

    def score(self, probs: np.ndarray) -> np.ndarray:
        """Probabilities of the next visit to objects 0-4 (``[5]``, reference first)."""
        return self.explorer.probabilities(self.prediction(probs), self.last)

    def select(self, probs: np.ndarray) -> int:
        """The next object (0-4), drawn by the rule from the strategy's own generator."""
        choice = self.explorer.draw(self.np_random, self.prediction(probs), self.last)
        self.last = choice
        return choice
