"""Pretrain a tactile trunk on touches of many fabrics (``tart robot pretrain``).

The trial's learner trains only a small head on a frozen trunk from a handful of
touches, so the trunk decides what the head can tell apart. This module trains
Inception-S's trunk (every stage up to the pooled 768 features) on a
:class:`~robot.training.touchset.TouchSet` with one of two objectives:

- ``simclr``: self-supervised contrastive learning (Chen et al. 2020) with the
  tactile twist of Sparsh (Higuera et al., CoRL 2024): the two views of a positive
  pair are two *different touches of one fabric* (other pose, yaw, depth), each
  randomly rotated (and, with ``augment``, pressed, lit and worn differently:
  :mod:`robot.training.augment`); every other fabric's views in the batch are negatives. The loss
  is NT-Xent (:func:`nt_xent`) on a two-layer projection of the features.
- ``supervised``: cross-entropy over the fabric identities of the touch set through
  a linear layer that is thrown away after training.

Either can see background-subtracted touches (``background=True``: the no-contact
frame is subtracted before the network, as Sparsh does); the choice is stored with
the weights and applied by the learner.

Everything random (weights, batches, rotations) comes from ``seed``, and training
runs on one CPU thread by default, so a pretraining run is reproducible.

Examples
--------
>>> import torch
>>> z = torch.eye(4)[[0, 1, 0, 1]].float()  # views 0,2 and 1,3 agree perfectly
>>> round(float(nt_xent(z, temperature=1.0)), 4)
0.5514
"""

from __future__ import annotations

import hashlib
import io
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F  # noqa: N812 - the usual name
from torch import Tensor, nn

from robot.model.inception import InceptionNet, ModelError
from robot.model.learner import rotated_crops
from robot.model.trunk_file import load_trunk
from robot.training.augment import gelsight_views
from robot.training.settings import PretrainSettings
from robot.training.touchset import TouchSet

__all__ = ["PretrainSettings", "Pretrained", "images_to_tensor", "load_trunk", "nt_xent",
           "pretrain", "save_trunk"]

@dataclass
class Pretrained:
    """A pretrained trunk: the network and what it was trained on."""

    net: InceptionNet
    settings: PretrainSettings
    card: dict[str, Any] = field(default_factory=dict)
    losses: list[float] = field(default_factory=list)


def nt_xent(z: Tensor, temperature: float) -> Tensor:
    """NT-Xent loss of ``2n`` embeddings where rows ``i`` and ``i + n`` are a positive pair.

    Each row is L2-normalised; for row ``i`` the loss is the cross-entropy of its
    positive among the other ``2n - 1`` rows under cosine similarity / ``temperature``
    (Chen et al. 2020, eq. 1), averaged over all ``2n`` rows.
    """
    n2 = z.shape[0]
    if n2 % 2:
        raise ValueError("nt_xent needs an even number of rows (pairs i, i + n)")
    z = F.normalize(z, dim=1)
    logits = z @ z.T / temperature
    logits = logits.masked_fill(torch.eye(n2, dtype=torch.bool, device=z.device), float("-inf"))
    n = n2 // 2
    target = torch.cat([torch.arange(n, n2), torch.arange(0, n)]).to(z.device)
    return F.cross_entropy(logits, target)


def images_to_tensor(images: np.ndarray, background: np.ndarray | None) -> Tensor:
    """Pooled touches (``[n, H, W, 3]`` grey levels) → ``[n, 3, H, W]`` in the learner's
    scale (``x / 127.5 - 1``), minus the no-contact frame's if ``background`` is given."""
    x = torch.from_numpy(np.ascontiguousarray(images, dtype=np.float32)).permute(0, 3, 1, 2)
    if background is None:
        return x / 127.5 - 1.0
    bg = torch.from_numpy(np.ascontiguousarray(background, dtype=np.float32)).permute(2, 0, 1)
    return (x - bg) / 127.5


def _views(x: Tensor, index: np.ndarray, rng: np.random.Generator,
           settings: PretrainSettings) -> Tensor:
    size = settings.input_size
    views = torch.cat([rotated_crops(x[i], rng.uniform(0.0, 360.0, 1), size) for i in index])
    if settings.augment:
        views = gelsight_views(views, rng, background=settings.background,
                               kinds=settings.augment)
    return views


def pretrain(touches: TouchSet, settings: PretrainSettings | None = None, *,
             progress: Callable[[int, float], None] | None = None) -> Pretrained:
    """Train an Inception-S trunk on ``touches`` (see the module docstring).

    Parameters
    ----------
    touches
        At least two fabrics with at least two touches each.
    settings
        :class:`PretrainSettings` (its defaults if ``None``).
    progress
        Called as ``progress(step, loss)`` after every step.
    """
    settings = settings or PretrainSettings()
    labels, names = touches.labels()
    counts = np.bincount(labels, minlength=len(names))
    usable = np.flatnonzero(counts >= 2)
    if len(usable) < 2:
        raise ModelError("pretraining needs at least two fabrics with two touches each")
    sequence = np.random.SeedSequence([int(settings.seed), 0x5E1F])
    init_seed, rng_seed = sequence.generate_state(2)
    rng = np.random.default_rng(int(rng_seed))
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(int(init_seed))
        net = InceptionNet("s", num_classes=4, dropout=0.0)
        width = net.num_features
        if settings.objective == "simclr":
            head: nn.Module = nn.Sequential(nn.Linear(width, 256), nn.ReLU(), nn.Linear(256, 128))
        else:
            head = nn.Linear(width, len(names))
    x = images_to_tensor(touches.images, touches.background if settings.background else None)
    by_fabric = [np.flatnonzero(labels == f) for f in range(len(names))]
    params = [p for n, p in net.named_parameters() if not n.startswith("fc.")]
    optimizer = torch.optim.AdamW(params + list(head.parameters()), lr=settings.lr,
                                  weight_decay=settings.weight_decay)
    schedule = torch.optim.lr_scheduler.OneCycleLR(optimizer, settings.lr, settings.steps,
                                                   pct_start=0.1)
    net.train()
    losses = []
    per_batch = min(settings.batch_fabrics, len(usable))
    for step in range(settings.steps):
        fabrics = rng.choice(usable, size=per_batch, replace=False)
        pairs = np.array([rng.choice(by_fabric[f], size=2, replace=False) for f in fabrics])
        views = _views(x, np.concatenate([pairs[:, 0], pairs[:, 1]]), rng, settings)
        h = net.features(views)
        if settings.objective == "simclr":
            loss = nt_xent(head(h), settings.temperature)
        else:
            target = torch.as_tensor(np.concatenate([fabrics, fabrics]), dtype=torch.long)
            loss = F.cross_entropy(head(h), target)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        schedule.step()
        losses.append(loss.item())
        if progress is not None:
            progress(step, losses[-1])
    net.eval()
    families = sorted({str(f) for f in touches.families})
    card = {"objective": settings.objective, "settings": settings.model_dump(),
            "fabrics": len(names), "touches": len(touches), "families": families,
            "final_loss": float(np.mean(losses[-20:])) if losses else None}
    return Pretrained(net, settings, card, losses)


def save_trunk(model: Pretrained, path: str | Path, *, command: str = "") -> dict[str, Any]:
    """Write the trunk's weights (``float16``, without ``fc``) and its model card.

    ``path`` gets the weights (a torch file holding ``{"state_dict", "card"}``) and
    ``path`` with ``.json`` the card alone: objective, settings, data, seed, the
    command, the date and the SHA-256 of the weights file. Returns the card.
    """
    path = Path(path)
    state = {k: (v.half() if v.is_floating_point() else v)
             for k, v in model.net.state_dict().items() if not k.startswith("fc.")}
    card = dict(model.card, command=command,
                created=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                torch=str(torch.__version__), format="tart-trunk-1", model="inception-s")
    buffer = io.BytesIO()
    torch.save({"state_dict": state, "card": card}, buffer)
    data = buffer.getvalue()
    path.parent.mkdir(parents=True, exist_ok=True)
    from protocols.atomic import atomic_write_bytes

    atomic_write_bytes(path, data)
    card = dict(card, sha256=hashlib.sha256(data).hexdigest(), bytes=len(data))
    atomic_write_bytes(path.with_suffix(".json"),
                       (json.dumps(card, indent=2, sort_keys=True) + "\n").encode())
    return dict(card)
