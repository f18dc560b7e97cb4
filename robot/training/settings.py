"""Settings of the offline training commands (``tart robot pretrain``, ``tart robot classify``).

Kept apart from :mod:`robot.training.pretrain` and :mod:`robot.training.classify_experiment` so
that the command
line can show their defaults without importing torch (the PsychoPy environment of
the session window has no torch).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

__all__ = ["ClassifySettings", "PretrainSettings"]

Objective = Literal["simclr", "supervised"]


@dataclass(frozen=True)
class PretrainSettings:
    """How a trunk is pretrained.

    Parameters
    ----------
    objective
        ``simclr`` or ``supervised`` (see the module docstring).
    background
        Subtract the no-contact frame from every touch first.
    steps, batch_fabrics
        Optimiser steps, and fabrics per batch (each contributes two touches).
    lr, weight_decay
        AdamW's learning rate and weight decay.
    temperature
        NT-Xent's temperature (``simclr``).
    input_size
        ``(rows, cols)`` of the rotate-then-crop copies (the learner's ``input_size``).
    seed
        Seeds the weights, the batches and the rotations.
    """

    objective: Objective = "simclr"
    background: bool = True
    steps: int = 600
    batch_fabrics: int = 32
    lr: float = 1e-3
    weight_decay: float = 1e-4
    temperature: float = 0.2
    input_size: tuple[int, int] = (72, 96)
    seed: int = 0


@dataclass(frozen=True)
class ClassifySettings:
    """The experiment's settings (defaults: the paper's 10 / 20 touches, a CPU-sized input).

    ``input_size`` 72 × 96 on a CPU (the default trial input); the paper's 240 × 320 on
    a GPU (``device="cuda"``).
    """

    train_per_fabric: int = 10
    val_per_fabric: int = 20
    steps: int = 300
    eval_every: int = 10
    batch_size: int = 32
    lr: float = 1e-3
    input_size: tuple[int, int] = (72, 96)
    runs: int = 3
    seed: int = 0
    device: str = "cpu"
