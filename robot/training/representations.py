"""Touch features from a trunk, for comparing representations on the same touches.

:func:`embed` runs a trunk over a :class:`~robot.training.touchset.TouchSet` as the
learner does (``rotations`` random rotate-then-crop copies of each touch, their
trunk features averaged), so the probe (:mod:`robot.training.probe`) sees what a trial's
head would see. :func:`make_trunk` builds the representations compared:

- ``random``: the default before ``tactile-v1``, Inception-S with random weights
  and batch norm calibrated on the touches themselves (the head mode's calibration);
- ``filterbank``: the fixed Gabor-energy statistics of :mod:`robot.model.filterbank`;
- a path: a trunk written by ``tart robot pretrain`` (:func:`robot.training.pretrain.save_trunk`).

Examples
--------
>>> net = make_trunk("filterbank")
>>> type(net).__name__
'FilterBankNet'
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from torch import nn

from robot.model.filterbank import FilterBankNet
from robot.model.inception import InceptionNet
from robot.model.learner import rotated_crops
from robot.model.registry import DEFAULT_INPUT_SIZE
from robot.training.pretrain import images_to_tensor, load_trunk
from robot.training.touchset import TouchSet

__all__ = ["embed", "make_trunk"]


def make_trunk(name: str | Path, *, seed: int = 0) -> nn.Module:
    """``random``, ``filterbank``, or the path of a pretrained trunk file."""
    if str(name) == "filterbank":
        return FilterBankNet(dropout=0.0).eval()
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        net = InceptionNet("s", num_classes=4, dropout=0.0)
    if str(name) != "random":
        load_trunk(net, name)
    return net.eval()


def embed(net: nn.Module, touches: TouchSet, *, background: bool = False,
          input_size: tuple[int, int] = DEFAULT_INPUT_SIZE, rotations: int = 4, seed: int = 0,
          calibrate: bool = False, chunk: int = 64) -> np.ndarray:
    """Mean trunk features of ``rotations`` random rotated copies per touch: ``[n, d]``.

    ``calibrate`` first sets every batch-norm layer's statistics from the copies
    themselves (one pass in training mode), as the learner does for untrained trunks.
    """
    rng = np.random.default_rng([int(seed), 0xE3B])
    x = images_to_tensor(touches.images, touches.background if background else None)
    angles = rng.uniform(0.0, 360.0, size=(len(x), rotations))
    norms = [m for m in net.modules() if isinstance(m, nn.BatchNorm2d)]
    if calibrate and norms:
        for bn in norms:
            bn.reset_running_stats()
            bn.momentum = None
        net.train()
        with torch.no_grad():
            for start in range(0, len(x), chunk):
                copies = torch.cat([rotated_crops(x[i], angles[i], input_size)
                                    for i in range(start, min(start + chunk, len(x)))])
                net.features(copies)
    net.eval()
    out = []
    with torch.no_grad():
        for start in range(0, len(x), chunk):
            idx = range(start, min(start + chunk, len(x)))
            copies = torch.cat([rotated_crops(x[i], angles[i], input_size) for i in idx])
            h = net.features(copies).reshape(len(idx), rotations, -1).mean(dim=1)
            out.append(h.double().numpy())
    return np.concatenate(out)
