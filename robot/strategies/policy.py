"""A learned exploration policy as a strategy: ``strategies: [{name: policy, path: FILE}]``.

``FILE`` is a stable-baselines3 model (``.zip``) trained on the Gymnasium environment
(:mod:`robot.gym`, ``observation="posterior"``, ``answers=False``; see
``docs/robot-gym.md``). Each round the strategy rebuilds the observation the policy was
trained on from what a strategy sees — the MC-dropout probabilities — and from its own
history (every object once in the initial phase, then its own choices), and touches the
platform the policy picks (0 = a new reference sample, 1-4 a comparison).

The policy's observation (:func:`policy_observation`) is defined here, once, and the
environment builds its ``posterior`` observation with the same function:

``posterior``: float32 ``[13]``: the match posterior ``mean_{m,k} p(i | o_k, m)`` of
comparisons 1-4; the MC standard deviation ``mean_k Std_m[p(i | o_k, m)]`` of each; the
touches of objects 0-4 so far over :data:`COUNT_SCALE` (clipped at 1).
``platform``: the object touched last (0-4). ``touches``: touches so far (clipped at the
largest the policy's space holds).

stable-baselines3 is imported only when a policy strategy is built (the ``rl`` extra:
``pip install -e ".[rl]"``); a protocol naming a missing file is refused when it loads.
A relative ``path`` is relative to the working folder. The file is read without
unpickling (:mod:`robot.strategies.policy_file`): a policy someone sent cannot run code.

Examples
--------
>>> import numpy as np
>>> probs = np.array([[[0.7, 0.1, 0.1, 0.1]], [[0.1, 0.1, 0.7, 0.1]]])  # 2 masks, 1 copy
>>> obs = policy_observation(probs, [1, 1, 1, 1, 1], platform=4)
>>> obs["posterior"][:4].astype(float).round(2).tolist()  # (0.7 + 0.1) / 2, ...
[0.4, 0.1, 0.4, 0.1]
>>> obs["posterior"][4:8].astype(float).round(2).tolist()  # |0.7 - 0.1| / 2
[0.3, 0.0, 0.3, 0.0]
>>> obs["posterior"][8:].astype(float).round(2).tolist(), obs["platform"], obs["touches"]
([0.1, 0.1, 0.1, 0.1, 0.1], 4, 5)
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from pydantic import field_validator

from protocols.errors import TartError
from robot.strategies.base import Strategy, StrategyParams, check_probs, register_strategy

if TYPE_CHECKING:
    from robot.strategies.policy_file import LoadedPolicy

__all__ = ["ALGORITHMS", "COUNT_SCALE", "OBSERVATION_SIZE", "Policy", "PolicyParams", "load_policy",
           "policy_observation"]

COUNT_SCALE = 10
"""Touches of one object that fill its count feature (more are clipped)."""

OBSERVATION_SIZE = 13
"""Length of the ``posterior`` vector: 4 posteriors, 4 MC standard deviations, 5 counts."""


def policy_observation(probs: np.ndarray, counts: Sequence[int], *, platform: int,
                       max_touches: int | None = None) -> dict[str, Any]:
    """The policy's observation from MC-dropout probabilities and the touches so far.

    Parameters
    ----------
    probs : numpy.ndarray
        ``[n_mc, n_ref, 4]`` (see :mod:`robot.strategies.base`).
    counts : sequence of int
        Touches of objects 0-4 so far (``[5]``).
    platform : int
        The object touched last.
    max_touches : int, optional
        Clip the touch count here (the largest the policy's space holds).

    Returns
    -------
    dict
        ``posterior`` (float32 ``[13]``), ``platform`` (int), ``touches`` (int).
    """
    probs = check_probs(probs)
    mean = probs.mean(axis=(0, 1))
    mean = mean / mean.sum()
    spread = probs.std(axis=0).mean(axis=0)
    counts = np.asarray(counts, dtype=np.float64)
    if counts.shape != (5,):
        raise ValueError(f"counts must hold objects 0-4, got shape {counts.shape}")
    scaled = np.minimum(counts / COUNT_SCALE, 1.0)
    touches = int(counts.sum())
    if max_touches is not None:
        touches = min(touches, max_touches)
    vector = np.concatenate([mean, spread, scaled]).astype(np.float32)
    return {"posterior": np.clip(vector, 0.0, 1.0), "platform": int(platform),
            "touches": touches}


_LOADED: dict[tuple[str, str], LoadedPolicy] = {}

ALGORITHMS = ("PPO", "A2C", "DQN")
"""stable-baselines3 algorithms whose models a policy strategy loads (discrete actions)."""


def load_policy(path: str | Path, algorithm: str = "PPO") -> LoadedPolicy:
    """The policy in ``path`` (a ``.zip`` written by ``algorithm.save``), read without
    unpickling (:func:`robot.strategies.policy_file.read_policy_file`).

    Loaded once per process (a run builds one strategy per trial).

    Parameters
    ----------
    path : str or Path
        The model file.
    algorithm : str
        One of :data:`ALGORITHMS`.

    Raises
    ------
    TartError
        When stable-baselines3 is not installed or the file does not load (one line): a
        file whose pickled fields would run code is refused before anything is read.
    """
    key = (str(Path(path).resolve()), algorithm)
    if key in _LOADED:
        return _LOADED[key]
    try:
        import stable_baselines3  # noqa: F401 - the policy classes the file is rebuilt on
    except ImportError:
        raise TartError("strategy 'policy' needs stable-baselines3: pip install -e \".[rl]\""
                        ) from None
    from robot.strategies.policy_file import read_policy_file

    model = read_policy_file(path, algorithm)
    _LOADED[key] = model
    return model


class PolicyParams(StrategyParams):
    """``path``: the policy file (``.zip``); ``algorithm``: the stable-baselines3 class that
    wrote it; ``deterministic``: take the policy's most likely action (``False``: sample
    it, seeded from the strategy's own generator)."""

    path: str = ""
    algorithm: Literal["PPO", "A2C", "DQN"] = "PPO"
    deterministic: bool = True

    @field_validator("path")
    @classmethod
    def _existing_file(cls, path: str) -> str:
        if not path:
            raise ValueError("give the policy file: {name: policy, path: FILE.zip}")
        if not Path(path).is_file():
            raise ValueError(f"no policy file {path!r} (relative paths: to the working folder)")
        return path


@register_strategy
class Policy(Strategy):
    """A learned policy (stable-baselines3) choosing the next platform."""

    name = "policy"
    order = 10
    Params = PolicyParams

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        if not self.params.path:  # type: ignore[attr-defined]
            raise TartError("strategy 'policy': give the policy file: "
                            "{name: policy, path: FILE.zip}")
        self.model = load_policy(self.params.path, self.params.algorithm)  # type: ignore[attr-defined]
        space = self.model.observation_space
        try:
            self.max_touches = int(space["touches"].n) - 1
            size = space["posterior"].shape
        except (KeyError, TypeError, AttributeError):
            raise TartError(f"{self.params.path}: the policy was not trained on the "  # type: ignore[attr-defined]
                            "environment's 'posterior' observation") from None
        if size != (OBSERVATION_SIZE,):
            raise TartError(f"{self.params.path}: its posterior observation has shape "  # type: ignore[attr-defined]
                            f"{size}, expected ({OBSERVATION_SIZE},)")
        self.reset()

    def reset(self, *, seed: int | None = None) -> None:
        """Start a trial: the initial phase touched every object once, object 4 last."""
        super().reset(seed=seed)
        self.counts = np.ones(5, dtype=np.int64)
        self.last = 4

    def action(self, probs: np.ndarray) -> int:
        """The policy's action for ``probs`` (0-4, or 5-8 for a policy that may answer)."""
        obs = policy_observation(probs, self.counts, platform=self.last,
                                 max_touches=self.max_touches)
        if self.params.deterministic:  # type: ignore[attr-defined]
            action, _ = self.model.predict(obs, deterministic=True)
        else:  # sample with a torch seed from this strategy's generator, leaving torch's own
            import torch

            with torch.random.fork_rng(devices=[]):
                torch.manual_seed(int(self.np_random.integers(2**31)))
                action, _ = self.model.predict(obs, deterministic=False, rng=self.np_random)
        return int(np.asarray(action).reshape(-1)[0])

    def score(self, probs: np.ndarray) -> np.ndarray:
        """One-hot of the chosen comparison (a reference touch scores none)."""
        scores = np.zeros(4)
        choice = self.action(probs)
        if 1 <= choice <= 4:
            scores[choice - 1] = 1.0
        return scores

    def select(self, probs: np.ndarray) -> int:
        """The platform (0-4) the policy touches next; an answer action is refused."""
        choice = self.action(probs)
        if not 0 <= choice <= 4:
            raise TartError(f"{self.params.path}: the policy answered (action {choice}); a "  # type: ignore[attr-defined]
                            "strategy only touches: train it with answers=False")
        self.counts[choice] += 1
        self.last = choice
        return choice
