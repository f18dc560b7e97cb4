"""The paper's supervised experiment (its Fig. 2): which model learns fabrics from few touches.

Not the active task: an N-fabric classification with ``train_per_fabric`` training
and ``val_per_fabric`` validation touches per fabric (the paper: 10 and 20),
every layer trained, no dropout, and the accuracy on the training and the
validation touches recorded every ``eval_every`` steps, for several runs (seeds)
of each model:

- ``inception-s``, ``inception-ri``: random initialisation (Inception-S, Inception-v3);
- ``inception-pt``: Inception-v3 from a local ImageNet weights file;
- ``inception-tactile``: Inception-S from a trunk written by ``tart robot pretrain``
  (the question the suite adds: does a tactile trunk learn faster from 10 touches?);

or any model the registry (:mod:`robot.model.registry`) offers for ``classify``
(``model_names("classify")``, read when asked: a model registered later is in it).
A model that needs a weights file gets ``imagenet_weights`` or ``trunk``, by the kind
of file it reads; the others start from their own initialisation.

Each step trains on a batch of random rotate-then-crop copies of the training
touches (the learner's augmentation); evaluation uses one fixed rotation per touch,
with batch-norm statistics recomputed from the training touches first (as the
learner's ``all`` mode does; see :meth:`robot.model.learner.Learner.predict`).

:func:`run_classification` returns the tidy record ``model, run, step, split,
accuracy`` that ``tart robot classify`` writes and ``tart analyze`` draws.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Sequence

import numpy as np
import pandas as pd
import torch
import torch.nn.functional as F  # noqa: N812 - the usual name
from torch import Tensor, nn

from protocols.records import CLASSIFY_COLUMNS as COLUMNS
from robot.model.learner import rotated_crops
from robot.model.registry import ModelError, model_names, model_spec
from robot.sensors.interface import PoseLimits, Sensor, sample_pose
from robot.training.pretrain import images_to_tensor
from robot.training.settings import ClassifySettings
from robot.training.touchset import TouchSet, pooled

__all__ = ["ClassifySettings", "classification_touches", "run_classification",
           "train_classifier"]


def classification_touches(sensor: Sensor, fabrics: Sequence[str], n_train: int, n_val: int,
                           seed: int, limits: PoseLimits | None = None
                           ) -> tuple[TouchSet, TouchSet]:
    """Training and validation touches of each fabric at random poses, seeded per fabric.

    A fabric's ``n_train + n_val`` touches are taken as one trial of the sensor (one
    ``reset``), so a replay sensor, which draws without replacement within a trial,
    never puts one recording in both sets.
    """
    parts: dict[str, tuple[list, list]] = {"train": ([], []), "val": ([], [])}
    for i, fabric in enumerate(fabrics):
        rng = np.random.default_rng([int(seed), i, 0xC1A5])
        sensor.reset(seed=int(rng.integers(2 ** 31)))
        poses = [sample_pose(rng, limits) for _ in range(n_train + n_val)]
        readings = sensor.touch_many([(fabric, p) for p in poses])
        for split, chunk in (("train", readings[:n_train]), ("val", readings[n_train:])):
            parts[split][0].extend(pooled(r.image) for r in chunk)
            parts[split][1].extend([fabric] * len(chunk))
    frame = sensor.no_contact_frame()
    background = pooled(frame) if frame is not None else np.zeros_like(  # a pooled touch's shape
        parts["train"][0][0], dtype=np.float32)
    train, val = (TouchSet(np.stack(images), tuple(names), ("",) * len(names), background)
                  for images, names in parts.values())
    return train, val


def _model(name: str, classes: int, *, imagenet_weights: str | None,
           trunk: str | None) -> tuple[nn.Module, bool]:
    """The network and whether it subtracts the no-contact frame.

    Every layer is trained and nothing is dropped, so dropout is 0; a model gets a
    weights file only if it needs one (the file of its kind).
    """
    spec = model_spec(name, "classify")
    files = {"imagenet": imagenet_weights, "trunk": trunk}
    weights = files[spec.weights] if spec.weights and spec.weights_required else None
    built = spec.build(num_classes=classes, dropout=0.0, weights=weights)
    return built.net, built.background


def _accuracy(net: nn.Module, x: Tensor, y: Tensor, chunk: int = 128) -> float:
    with torch.no_grad():
        logits = torch.cat([net(x[i:i + chunk]) for i in range(0, len(x), chunk)])
    return float((logits.argmax(1) == y).float().mean())


def _recalibrate(net: nn.Module, x: Tensor, chunk: int = 128) -> None:
    norms = [m for m in net.modules() if isinstance(m, nn.BatchNorm2d)]
    for bn in norms:
        bn.reset_running_stats()
        bn.momentum = None
    net.eval()
    with torch.no_grad():
        for bn in norms:
            bn.train()
        for i in range(0, len(x), chunk):
            if len(x[i:i + chunk]) > 1:
                net(x[i:i + chunk])
    net.eval()


def train_classifier(name: str, train: TouchSet, val: TouchSet, settings: ClassifySettings,
                     run: int, *, imagenet_weights: str | None = None,
                     trunk: str | None = None) -> pd.DataFrame:
    """One run of one model: ``model, run, step, split, accuracy`` every ``eval_every``
    steps (and at step 0, before training)."""
    labels, names = train.labels()
    index = {n: i for i, n in enumerate(names)}
    val_y = torch.as_tensor([index[f] for f in val.fabrics])
    # the model's place among the experiment's models (registration order) keeps its seeds
    slot = model_names("classify").index(model_spec(name, "classify").name)
    sequence = np.random.SeedSequence([int(settings.seed), run, slot])
    init_seed, rng_seed = sequence.generate_state(2)
    rng = np.random.default_rng(int(rng_seed))
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(int(init_seed))
        net, subtract = _model(name, len(names), imagenet_weights=imagenet_weights, trunk=trunk)
    device = torch.device(settings.device)
    net.to(device)
    x_train = images_to_tensor(train.images, train.background if subtract else None)
    x_val = images_to_tensor(val.images, val.background if subtract else None)

    def fixed(x: Tensor) -> Tensor:  # one rotation per touch, drawn once
        angles = rng.uniform(0.0, 360.0, len(x))
        return torch.cat([rotated_crops(x[i], angles[i:i + 1], settings.input_size)
                          for i in range(len(x))]).to(device)

    eval_train, eval_val = fixed(x_train), fixed(x_val)
    y_train = torch.as_tensor(labels, device=device)
    val_y = val_y.to(device)
    optimizer = torch.optim.Adam(net.parameters(), lr=settings.lr)
    rows = []

    def evaluate(step: int) -> None:
        _recalibrate(net, eval_train)
        for split, x, y in (("train", eval_train, y_train), ("val", eval_val, val_y)):
            rows.append({"model": name, "run": run, "step": step, "split": split,
                         "accuracy": _accuracy(net, x, y)})

    evaluate(0)
    for step in range(1, settings.steps + 1):
        pick = rng.integers(len(x_train), size=settings.batch_size)
        batch = torch.cat([rotated_crops(x_train[i], rng.uniform(0.0, 360.0, 1),
                                         settings.input_size) for i in pick]).to(device)
        net.train()
        loss = F.cross_entropy(net(batch), y_train[torch.as_tensor(pick, device=device)])
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        if step % settings.eval_every == 0 or step == settings.steps:
            evaluate(step)
    return pd.DataFrame(rows)


def run_classification(sensor: Sensor, fabrics: Sequence[str], models: Sequence[str],
                       settings: ClassifySettings | None = None, *,
                       imagenet_weights: str | None = None, trunk: str | None = None,
                       skip: Collection[tuple[str, int]] = (),
                       on_run: Callable[[pd.DataFrame], None] | None = None) -> pd.DataFrame:
    """Every model's ``runs`` runs on the same touches: the tidy record.

    Training and validation touches are drawn once (from ``settings.seed``) and shared
    by every model and run, so models are compared on the same touches; runs differ in
    the weights' initialisation (or the head's, for pretrained models), the batches and
    the rotations. A run depends only on the settings, the model and its index, so
    the ``(model, run)`` pairs in ``skip`` (done earlier) are left out and the others
    are the same as in one uninterrupted call. ``on_run`` receives each run's rows as
    soon as it ends (``tart robot classify`` writes them then).
    """
    settings = settings or ClassifySettings()
    if len(set(fabrics)) < 2:
        raise ModelError("classification needs at least two fabrics")
    files = {"imagenet": imagenet_weights, "trunk": trunk}
    for name in models:  # every model's needs, before any touch is drawn
        spec = model_spec(name, "classify")
        spec.check_input(settings.input_size)
        if spec.weights and spec.weights_required:
            spec.check_weights(files[spec.weights])
    done = set(skip)
    todo = [(name, run) for name in models for run in range(settings.runs)
            if (name, run) not in done]
    if not todo:
        return pd.DataFrame(columns=list(COLUMNS))
    train, val = classification_touches(sensor, fabrics, settings.train_per_fabric,
                                        settings.val_per_fabric, settings.seed)
    parts = []
    for name, run in todo:
        part = train_classifier(name, train, val, settings, run,
                                imagenet_weights=imagenet_weights, trunk=trunk)
        parts.append(part)
        if on_run is not None:
            on_run(part)
    return pd.concat(parts, ignore_index=True)
