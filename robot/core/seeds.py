"""A robot trial's seeds: one public function of (run seed, repetition, agent, design trial).

Everything random in a robot trial — the touch poses, the learner's weights,
rotations, batches and dropout masks, the strategy's own draws and the
sensor's noise — comes from the four streams of :class:`TrialSeeds`, and those
come from :func:`trial_seeds` alone. The trial loop (:func:`robot.runs.trial.run_trial`)
and the hardware dry run (:func:`robot.cli.hardware.dry_run`) both take them
from here, so the dry run checks exactly the poses the arm will be sent.

What the key holds, and why:

``run_seed``
    The protocol's ``seed``.
``repetition``
    ``0 .. seeds-1`` (the protocol's ``seeds``): repeated runs are
    independent draws.
``agent``
    Who the trajectory belongs to: the participant a matched run copies, or
    ``None`` for the robot's own runs. Two participants' matched runs are
    therefore independent draws (a strategy matched to ten participants is
    ten samples, not ten copies of one).
``design_trial``
    The canonical design trial (the trial number when there is no design), so
    a layout met at different positions of two sessions gets the same seed.

What the key leaves out, on purpose: the strategy and the budget. Every
strategy and budget of one agent meets the same initial touches, learner
initialisation and noise, which pairs them trial by trial (McNemar, Cochran's
Q), and a smaller budget is exactly the prefix of a larger one.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np

__all__ = ["TrialSeeds", "trial_seeds"]

_DOMAIN = 0x5EED2  # separates these streams from every other SeedSequence in the suite


@dataclass(frozen=True)
class TrialSeeds:
    """The independent random streams of one robot trial (unsigned 32-bit seeds)."""

    pose: int
    learner: int
    strategy: int
    sensor: int

    def pose_rng(self) -> np.random.Generator:
        """A fresh generator of the trial's touch poses (first touch first)."""
        return np.random.default_rng(self.pose)


def _label_key(agent: str | None) -> int:
    if agent is None:
        return 0
    return 1 + int.from_bytes(hashlib.sha256(agent.encode("utf-8")).digest()[:7], "little")


def trial_seeds(run_seed: int, repetition: int, agent: str | None,
                design_trial: int) -> TrialSeeds:
    """The seeds of one trial.

    Parameters
    ----------
    run_seed
        The protocol's ``seed`` (>= 0).
    repetition
        Which of the protocol's ``seeds`` repetitions (0-based).
    agent
        The participant a matched run copies, or ``None`` for an unmatched run.
    design_trial
        The canonical design trial id (or the trial number without a design).

    Returns
    -------
    TrialSeeds

    Examples
    --------
    >>> a = trial_seeds(0, 0, "01", 5)
    >>> a == trial_seeds(0, 0, "01", 5)
    True
    >>> a == trial_seeds(0, 0, "02", 5), a == trial_seeds(0, 1, "01", 5)
    (False, False)
    """
    for name, value in (("run_seed", run_seed), ("repetition", repetition),
                        ("design_trial", design_trial)):
        if int(value) < 0:
            raise ValueError(f"{name} must be >= 0, got {value}")
    sequence = np.random.SeedSequence(
        [int(run_seed), int(repetition), _label_key(agent), int(design_trial), _DOMAIN])
    pose, learner, strategy, sensor = (int(s) for s in sequence.generate_state(4))
    return TrialSeeds(pose=pose, learner=learner, strategy=strategy, sensor=sensor)
