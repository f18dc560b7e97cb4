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

Trained to convergence (``settings.patience``), a run stops where
:func:`plateau_reached` says its validation accuracy has plateaued. Such a run can take
hours on a CPU, so with a ``checkpoint`` file it saves its whole state (weights, the
optimiser's moments, both random generators, the rows so far) at an evaluation every
few minutes, and a later call resumes from there: the run's record is the one an
uninterrupted run gives.
"""

from __future__ import annotations

import io
import time
from collections.abc import Callable, Collection, Sequence
from pathlib import Path

import numpy as np
import pandas as pd
import torch
import torch.nn.functional as F  # noqa: N812 - the usual name
from torch import Tensor, nn

from protocols.atomic import atomic_write_bytes
from protocols.records import CLASSIFY_COLUMNS as COLUMNS
from robot.model.learner import rotated_crops
from robot.model.registry import ModelError, model_names, model_spec
from robot.sensors.interface import PoseLimits, Sensor, sample_pose
from robot.training.plateau import plateau_reached
from robot.training.pretrain import images_to_tensor
from robot.training.settings import ClassifySettings
from robot.training.touchset import TouchSet, pooled

__all__ = ["ClassifySettings", "classification_touches", "plateau_reached",
           "run_classification", "train_classifier"]

CHECKPOINT_EVERY_S = 300.0
"""Least wall time between two checkpoints of a run (each is its weights and the
optimiser's moments: ~0.3 GB for Inception-v3)."""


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


def _checkpoint_key(name: str, run: int, settings: ClassifySettings) -> dict:
    return {"model": name, "run": int(run),
            "settings": {k: (list(v) if isinstance(v, tuple) else v)
                         for k, v in settings.model_dump().items() if k != "runs"}}


def _read_checkpoint(path: Path | None, key: dict) -> dict | None:
    """A run's saved state if ``path`` holds one of this run and settings, else ``None``
    (a damaged or foreign file is ignored: the run starts again)."""
    if path is None or not path.is_file():
        return None
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception:  # a file cut short by a crash: start the run again
        return None
    return state if isinstance(state, dict) and state.get("key") == key else None


def train_classifier(name: str, train: TouchSet, val: TouchSet, settings: ClassifySettings,
                     run: int, *, imagenet_weights: str | None = None,
                     trunk: str | None = None, checkpoint: Path | None = None,
                     checkpoint_every_s: float = CHECKPOINT_EVERY_S,
                     on_eval: Callable[[int, float], None] | None = None) -> pd.DataFrame:
    """One run of one model: ``model, run, step, split, accuracy`` every ``eval_every``
    steps (and at step 0, before training), until ``settings.steps`` or, with
    ``settings.patience``, the plateau (:func:`plateau_reached`).

    ``checkpoint``: a file where the run's state is saved at an evaluation at most every
    ``checkpoint_every_s`` seconds, and from which it resumes if the file holds this
    run (same model, run and settings); it is deleted when the run ends. ``on_eval``
    gets each evaluation's step and validation accuracy (for a progress display).
    """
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
    rows: list[dict] = []
    val_curve: list[float] = []
    key = _checkpoint_key(name, run, settings)

    def evaluate(step: int) -> None:
        _recalibrate(net, eval_train)
        for split, x, y in (("train", eval_train, y_train), ("val", eval_val, val_y)):
            rows.append({"model": name, "run": run, "step": step, "split": split,
                         "accuracy": _accuracy(net, x, y)})
        val_curve.append(rows[-1]["accuracy"])
        if on_eval is not None:
            on_eval(step, rows[-1]["accuracy"])

    def stopped() -> bool:
        return settings.patience is not None and plateau_reached(
            val_curve, settings.patience) is not None

    def save(step: int) -> None:
        state = {"key": key, "step": step, "rows": rows, "net": net.state_dict(),
                 "optimizer": optimizer.state_dict(), "numpy": rng.bit_generator.state,
                 "torch": torch.get_rng_state()}
        buffer = io.BytesIO()
        torch.save(state, buffer)
        atomic_write_bytes(checkpoint, buffer.getvalue())

    saved = _read_checkpoint(checkpoint, key)
    if saved is not None:
        net.load_state_dict(saved["net"])
        optimizer.load_state_dict(saved["optimizer"])
        rng.bit_generator.state = saved["numpy"]
        torch.set_rng_state(saved["torch"])
        rows.extend(saved["rows"])
        val_curve.extend(r["accuracy"] for r in rows if r["split"] == "val")
        start = int(saved["step"]) + 1
    else:
        evaluate(0)
        start = 1
    last_save = time.monotonic()
    for step in range(start, settings.steps + 1):
        if stopped():
            break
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
            if (checkpoint is not None and step < settings.steps and not stopped()
                    and time.monotonic() - last_save >= checkpoint_every_s):
                save(step)
                last_save = time.monotonic()
    if checkpoint is not None:
        checkpoint.unlink(missing_ok=True)
    return pd.DataFrame(rows)


def run_classification(sensor: Sensor, fabrics: Sequence[str], models: Sequence[str],
                       settings: ClassifySettings | None = None, *,
                       imagenet_weights: str | None = None, trunk: str | None = None,
                       skip: Collection[tuple[str, int]] = (),
                       on_run: Callable[[pd.DataFrame], None] | None = None,
                       checkpoints: Path | None = None,
                       on_eval: Callable[[int, float], None] | None = None) -> pd.DataFrame:
    """Every model's ``runs`` runs on the same touches: the tidy record.

    Training and validation touches are drawn once (from ``settings.seed``) and shared
    by every model and run, so models are compared on the same touches; runs differ in
    the weights' initialisation (or the head's, for pretrained models), the batches and
    the rotations. A run depends only on the settings, the model and its index, so
    the ``(model, run)`` pairs in ``skip`` (done earlier) are left out and the others
    are the same as in one uninterrupted call. ``on_run`` receives each run's rows as
    soon as it ends (``tart robot classify`` writes them then). ``checkpoints``: a
    folder for each unfinished run's saved state (``<model>-run<N>.pt``; see
    :func:`train_classifier`), so a run cut short resumes where it was saved.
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
        part = train_classifier(
            name, train, val, settings, run, imagenet_weights=imagenet_weights, trunk=trunk,
            checkpoint=None if checkpoints is None else checkpoints / f"{name}-run{run}.pt",
            on_eval=on_eval)
        parts.append(part)
        if on_run is not None:
            on_run(part)
    return pd.concat(parts, ignore_index=True)
